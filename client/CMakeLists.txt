# vte-client: filled in by the serving issue.
