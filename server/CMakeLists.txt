# vte-server: the serving library with bundles loaded by vte::LoadBundle.
vte_add_binary(vte-server SOURCES main.cc DEPS vte_serving vte_bundle vte_nn)
