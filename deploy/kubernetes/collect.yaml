# After deploy/kubernetes/sweep.yaml's Indexed Job: merges the finished cases on the shared
# volume into the study's tables (the same bytes as the one-command study), or fails naming the
# missing cases (its log: `kubectl logs job/vdyn-collect`).
#
#   kubectl wait --for=condition=complete job/vdyn-sweep --timeout=2h
#   kubectl apply -f deploy/kubernetes/collect.yaml
apiVersion: batch/v1
kind: Job
metadata:
  name: vdyn-collect
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: collect
          image: vdyn-supervisor:latest
          # The same study arguments as sweep.yaml's.
          args: ["sweep", "results", "--collect", "/sweep"]
          resources:
            requests:
              cpu: "1"
              memory: 512Mi
          volumeMounts:
            - name: sweep
              mountPath: /sweep
      volumes:
        - name: sweep
          persistentVolumeClaim:
            claimName: vdyn-sweep
