# A study as a Kubernetes Indexed Job (`supervisor sweep`): pod i runs case i of the study into
# its own folder on a shared volume; deploy/kubernetes/collect.yaml then merges the tables.
#
#   supervisor sweep results --list | wc -l      # the number of cases: set `completions` to it
#   kubectl apply -f deploy/kubernetes/sweep.yaml
#   kubectl wait --for=condition=complete job/vdyn-sweep --timeout=2h
#   kubectl apply -f deploy/kubernetes/collect.yaml
#
# The image is deploy/Dockerfile's. Another study: change the arguments after `sweep` here and in
# collect.yaml alike (the same arguments list the same cases), and `completions`.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: vdyn-sweep
spec:
  # Every pod writes its case into the same volume, from any node.
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 20Gi # `results` writes about 0.5 GB of traces
---
apiVersion: batch/v1
kind: Job
metadata:
  name: vdyn-sweep
spec:
  completionMode: Indexed
  completions: 194 # `supervisor sweep results --list | wc -l`
  parallelism: 16
  # A case that fails is retried on its own (Kubernetes 1.29 and later), not the whole job.
  backoffLimitPerIndex: 2
  maxFailedIndexes: 10
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: case
          image: vdyn-supervisor:latest # your registry's copy of deploy/Dockerfile's image
          # The job controller sets JOB_COMPLETION_INDEX in every pod; Kubernetes expands
          # $(JOB_COMPLETION_INDEX) in the arguments from the container's environment.
          args:
            - sweep
            - results
            - --case
            - $(JOB_COMPLETION_INDEX)
            - --out
            - /sweep
          resources:
            # One core a case in one process; 2 with --processes (plant and controller take turns
            # on one core, the supervisor records on the other). A case's three processes are
            # one pod's: iceoryx2's shared memory is host-local.
            requests:
              cpu: "1"
              memory: 512Mi
            limits:
              memory: 1Gi
          volumeMounts:
            - name: sweep
              mountPath: /sweep
            # iceoryx2's shared memory, for --processes: more than the runtime's 64 MiB default.
            - name: shm
              mountPath: /dev/shm
      volumes:
        - name: sweep
          persistentVolumeClaim:
            claimName: vdyn-sweep
        - name: shm
          emptyDir:
            medium: Memory
            sizeLimit: 256Mi
