// A library linked without --no-undefined that needs a symbol nobody defines: dlopen(RTLD_NOW)
// must fail and the loader must name the library and the symbol.
namespace teflow {
void FunctionThatDoesNotExist(int);
}
extern "C" __attribute__((visibility("default"))) void uses_missing_symbol() {
  teflow::FunctionThatDoesNotExist(1);
}
