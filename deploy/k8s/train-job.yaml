# Trains the VTE stage of Hopper data-parallel on 4 pods: an Indexed Job
# whose completion index is the rank, joined through c10d's TCPStore on pod 0
# (vte-train-hopper-0.vte-train, the stable name the headless Service gives
# it) and a Gloo process group. Data, the LOVE run it reads and the run
# folder live on the shared volume; rank 0 alone writes the run folder. A
# rank that fails stops the others within the collective timeout; the Job
# retries the pods and `--resume` continues every rank from the last
# checkpoint (any world size resumes it).
#   kubectl apply -f deploy/k8s/datasets-pvc.yaml   # then copy hopper.h5
#                                                   # and runs/hopper/love in
#   kubectl apply -f deploy/k8s/train-job.yaml
apiVersion: v1
kind: Service
metadata:
  name: vte-train
  labels:
    app.kubernetes.io/name: vte-train
    app.kubernetes.io/part-of: vte
spec:
  clusterIP: None  # headless: a DNS name per pod, no load balancing
  selector:
    app.kubernetes.io/name: vte-train
  ports:
    - name: rendezvous
      port: 29500
      targetPort: 29500
---
apiVersion: batch/v1
kind: Job
metadata:
  name: vte-train-hopper
  labels:
    app.kubernetes.io/name: vte-train
    app.kubernetes.io/part-of: vte
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4  # every rank at once: the rendezvous waits for all
  backoffLimit: 8
  template:
    metadata:
      labels:
        app.kubernetes.io/name: vte-train
        app.kubernetes.io/part-of: vte
    spec:
      restartPolicy: Never
      subdomain: vte-train  # <pod>.vte-train resolves to each pod
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        fsGroupChangePolicy: OnRootMismatch
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: train
          image: vte:0.1.0
          imagePullPolicy: IfNotPresent
          workingDir: /opt/vte
          command: ["vte-trainer"]
          args:
            - vte
            - --config
            - configs/pipeline_hopper.pbtxt
            - --dataset
            - /data/hopper.h5
            - --love
            - /data/runs/hopper/love
            - --out
            - /data/runs/hopper/vte
            - --resume
            - --dist_timeout
            - "300"
          env:
            - name: RANK
              valueFrom:
                fieldRef:
                  fieldPath: metadata.annotations['batch.kubernetes.io/job-completion-index']
            - name: WORLD_SIZE
              value: "4"
            - name: MASTER_ADDR
              value: vte-train-hopper-0.vte-train
            - name: MASTER_PORT
              value: "29500"
            - name: OPENBLAS_NUM_THREADS
              value: "1"
            - name: OMP_NUM_THREADS
              value: "1"
          ports:
            - name: rendezvous
              containerPort: 29500
          resources:
            requests:
              cpu: "1"
              memory: 2Gi
            limits:
              cpu: "1"
              memory: 4Gi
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
