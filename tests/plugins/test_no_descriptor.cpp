// A shared library with code but no pretouch descriptor.
extern "C" int pretouch_test_something(int x) {
  return x + 1;
}
