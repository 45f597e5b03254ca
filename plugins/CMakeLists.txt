# Pluggable backends: the NLopt optimizer adapter.
add_subdirectory(nlopt)
# The shared-library loader for mechanism plugins.
add_subdirectory(loader)
