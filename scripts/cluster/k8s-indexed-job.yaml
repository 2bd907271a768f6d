# Nightly design-space scan as a Kubernetes Indexed Job: pod K of N runs the
# K-th deterministic slice of the plan (K = $JOB_COMPLETION_INDEX) into one
# dataset folder on a shared ReadWriteMany volume; a retried pod resumes.
#
#   kubectl apply -f scripts/cluster/k8s-indexed-job.yaml
#
# Keep `completions`, `parallelism` and SHARDS equal. The image must contain
# the rotorsweep binary and the specs (e.g. built from this repository with
# `cargo install --path .` and `COPY sweeps /sweeps`).
# scripts/cluster/k8s-template-check.sh checks this file's structure and runs
# its container command once per index (docs/cluster.md).
apiVersion: batch/v1
kind: Job
metadata:
  name: rotorsweep-nightly
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimitPerIndex: 3
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: rotorsweep
          image: registry.example.org/rotorsweep:latest
          env:
            - name: SHARDS
              value: "16"
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec rotorsweep run /sweeps/nightly.toml --out /data/rotorsweep
              --threads 0 --shard "$JOB_COMPLETION_INDEX/$SHARDS" --resume --quiet
          resources:
            requests: { cpu: "8", memory: 1Gi }
            limits: { memory: 2Gi }
          volumeMounts:
            - { name: data, mountPath: /data }
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: rotorsweep-data   # ReadWriteMany (NFS, CephFS, …)
