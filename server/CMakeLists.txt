# vte-server: filled in by the serving issue.
