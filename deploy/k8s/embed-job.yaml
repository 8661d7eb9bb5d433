# Embeds one large dataset in 8 shards: pod i (its completion index) runs
# `vte-client embed --shard_index i --shard_count 8` (every 8th episode from
# i) and writes hopper-embeddings-<i>.csv beside the dataset. The client
# balances its calls over every server pod behind the headless Service; the
# vte-client label lets it through the server's NetworkPolicy. The root
# filesystem is read-only: the CSV (and its temporary) go to /data.
#   kubectl apply -f deploy/k8s/datasets-pvc.yaml   # then copy hopper.h5 in
#   kubectl apply -f deploy/k8s/embed-job.yaml
apiVersion: batch/v1
kind: Job
metadata:
  name: vte-embed-hopper
  labels:
    app.kubernetes.io/name: vte-embed
    app.kubernetes.io/part-of: vte
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 4
  backoffLimit: 8
  template:
    metadata:
      labels:
        app.kubernetes.io/name: vte-embed
        app.kubernetes.io/part-of: vte
        vte-client: "true"
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        # no recursive chown of the shared volume once its root matches
        fsGroupChangePolicy: OnRootMismatch
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: embed
          image: vte:0.1.0
          imagePullPolicy: IfNotPresent
          workingDir: /opt/vte
          command: ["vte-client"]
          args:
            - embed
            - --server
            - dns:///vte-server.$(POD_NAMESPACE).svc.cluster.local:8500
            - --model
            - hopper
            - --dataset
            - /data/hopper.h5
            - --out
            - /data/hopper-embeddings-$(SHARD_INDEX).csv
            - --shard_index
            - $(SHARD_INDEX)
            - --shard_count
            - "8"
            - --timeout
            - "120"
          env:
            - name: POD_NAMESPACE
              valueFrom:
                fieldRef:
                  fieldPath: metadata.namespace
            - name: SHARD_INDEX
              valueFrom:
                fieldRef:
                  fieldPath: metadata.annotations['batch.kubernetes.io/job-completion-index']
          resources:
            requests:
              cpu: 250m
              memory: 256Mi
            limits:
              cpu: "1"
              memory: 1Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: datasets
              mountPath: /data
      volumes:
        - name: datasets
          persistentVolumeClaim:
            claimName: vte-datasets
