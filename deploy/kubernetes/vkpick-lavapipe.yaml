# vkpick serve on CPU nodes (Mesa's lavapipe, the image installs mesa-vulkan-drivers): the
# GPU Deployment of vkpick.yaml without the GPU, with more CPU (lavapipe uses every core it
# is given). Its pods carry variant: lavapipe, so the two Deployments never select each
# other's pods; the Service (the same as vkpick.yaml's) selects app: vkpick, so GPU and CPU
# replicas may serve behind it together, or either alone.
# The token comes from a Secret (kubectl create secret generic vkpick-token
# --from-file=token=./token); the scene from a ConfigMap or volume at /srv/vkpick/scene.
# The image holds /usr/local/bin/vkpick, the Vulkan loader, Mesa's lavapipe and curl (for
# the probes).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: vkpick-lavapipe
  labels: {app: vkpick, variant: lavapipe}
spec:
  replicas: 3
  selector:
    matchLabels: {app: vkpick, variant: lavapipe}
  template:
    metadata:
      labels: {app: vkpick, variant: lavapipe}
    spec:
      terminationGracePeriodSeconds: 40  # SIGTERM finishes what is in flight (--request-timeout-ms 30000)
      containers:
        - name: vkpick
          image: registry.example.com/vkpick:latest
          # --device picks lavapipe where several Vulkan devices are listed (vkpick devices).
          args: [serve, --mesh, /srv/vkpick/scene/model.obj, --camera, /srv/vkpick/scene/camera.json,
                 --listen, "0.0.0.0:8080", --allow-remote, --token-file, /etc/vkpick/token]
          env:
            - {name: VKPICK_VALIDATION, value: "0"}
          ports:
            - {name: http, containerPort: 8080}
          resources:
            requests: {cpu: "8", memory: 2Gi}
            limits: {cpu: "8", memory: 4Gi}
          # Every request needs the token, the probes too: exec probes read it from the Secret.
          # Ready only while health is "ok" (recovering, stalled and shutting_down are 503).
          readinessProbe:
            exec:
              command: [sh, -c, 'curl -fsS -m 2 -H "Authorization: Bearer $(cat /etc/vkpick/token)" http://127.0.0.1:8080/v1/health']
            periodSeconds: 2
            failureThreshold: 1
          # Alive while it answers at all (info never waits for the device). A device that
          # cannot be made again ends the process with status 3, and Kubernetes restarts it.
          livenessProbe:
            exec:
              command: [sh, -c, 'curl -sS -m 5 -o /dev/null -H "Authorization: Bearer $(cat /etc/vkpick/token)" http://127.0.0.1:8080/v1/info']
            initialDelaySeconds: 30
            periodSeconds: 10
            failureThreshold: 3
          startupProbe:
            exec:
              command: [sh, -c, 'curl -sS -m 2 -o /dev/null -H "Authorization: Bearer $(cat /etc/vkpick/token)" http://127.0.0.1:8080/v1/info']
            periodSeconds: 2
            failureThreshold: 60
          volumeMounts:
            - {name: token, mountPath: /etc/vkpick, readOnly: true}
            - {name: scene, mountPath: /srv/vkpick/scene, readOnly: true}
      volumes:
        - name: token
          secret: {secretName: vkpick-token}
        - name: scene
          configMap: {name: vkpick-scene}
---
apiVersion: v1
kind: Service
metadata:
  name: vkpick
spec:
  selector: {app: vkpick}
  ports:
    - {name: http, port: 80, targetPort: http}
