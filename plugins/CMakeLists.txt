# Pluggable backends: the NLopt optimizer adapter.
add_subdirectory(nlopt)
