/* A counting malloc: every allocation entry point of the C library, linked into the test
 * program so that the statically linked impmap (whose Rust allocator calls malloc) goes
 * through it. The calls are counted while `impmap_test_counting` is nonzero and forwarded to
 * glibc's own implementations (__libc_malloc and friends). */
#include <errno.h>
#include <stddef.h>

extern void* __libc_malloc(size_t);
extern void* __libc_calloc(size_t, size_t);
extern void* __libc_realloc(void*, size_t);
extern void* __libc_memalign(size_t, size_t);
extern void __libc_free(void*);

volatile int impmap_test_counting = 0;
volatile long impmap_test_allocations = 0;

static void count(void) {
  if (impmap_test_counting) ++impmap_test_allocations;
}

void* malloc(size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(size_t k, size_t n) {
  count();
  return __libc_calloc(k, n);
}
void* realloc(void* p, size_t n) {
  count();
  return __libc_realloc(p, n);
}
void free(void* p) {
  if (p) count();
  __libc_free(p);
}
void* memalign(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
void* aligned_alloc(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  count();
  void* p = __libc_memalign(a, n);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
