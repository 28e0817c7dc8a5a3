// A shared library that is not a teflow plugin (exports no descriptor).
extern "C" __attribute__((visibility("default"))) int some_other_library_function() { return 7; }
