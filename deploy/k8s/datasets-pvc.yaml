# Shared storage for the embedding Job: the dataset to embed (hopper.h5 at
# the volume's root) and the per-shard CSV files it writes. ReadWriteMany,
# since the shards run in parallel pods, possibly on different nodes.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: vte-datasets
  labels:
    app.kubernetes.io/part-of: vte
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 10Gi
