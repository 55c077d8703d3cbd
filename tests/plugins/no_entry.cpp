// A shared library without the seqalloc entry point: loading it must fail cleanly.
extern "C" int not_a_policy(void) {
    return 42;
}
