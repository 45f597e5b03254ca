// A shared library that is not a pkmcal plugin: it has no pkmcal_plugin_descriptor.
extern "C" __attribute__((visibility("default"))) int pkmcal_test_not_a_plugin() { return 42; }
