# Loads the dashboards in /var/lib/grafana/dashboards (deploy/grafana/dashboards).
apiVersion: 1
providers:
  - name: vte
    folder: vte
    type: file
    options:
      path: /var/lib/grafana/dashboards
