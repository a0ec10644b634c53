/*
 * alloc_counter.c - counts heap calls (malloc, calloc, realloc, free) while switched on, for
 * tests/test_alloc.c and the benchmark. Normal builds replace the allocator for the whole
 * process (shared libraries included), forwarding to glibc's __libc_* functions; sanitizer
 * builds, whose runtime owns the allocator, link with --wrap instead (FDI_ALLOC_WRAP) and see
 * the calls from our own code only.
 */
#include "alloc_counter.h"

#include <stdlib.h>
#include <string.h>

static int counting;
static long calls, allocations, fail_at, failed;

/* The executable's code (GNU ld's symbols): the allocations to fail are our own code's, linked
 * in statically. libconfig and glibc, shared, do not survive a failed malloc (libconfig's
 * config_init dereferences it), so failing theirs would test them, not us. */
extern char __executable_start, etext;

/* Whether this allocation, made from ra, is the one to fail (our own code's, counted ones). */
static int fails(const void *ra) {
  if (!counting || fail_at <= 0) return 0;
  if ((const char *)ra < &__executable_start || (const char *)ra >= &etext) return 0;
  allocations++;
  if (fail_at > 0 && allocations == fail_at) {
    failed++;
    return 1;
  }
  return 0;
}

#ifdef FDI_ALLOC_WRAP
#define ALLOC(name) __wrap_##name
#define REAL(name)  __real_##name
#else
#define ALLOC(name) name
#define REAL(name)  __libc_##name
#endif

void *REAL(malloc)(size_t n);
void *REAL(calloc)(size_t n, size_t size);
void *REAL(realloc)(void *p, size_t n);
void REAL(free)(void *p);
void *ALLOC(malloc)(size_t n);
void *ALLOC(calloc)(size_t n, size_t size);
void *ALLOC(realloc)(void *p, size_t n);
void ALLOC(free)(void *p);

void *ALLOC(malloc)(size_t n) {
  calls += counting;
  return fails(__builtin_return_address(0)) ? NULL : REAL(malloc)(n);
}
void *ALLOC(calloc)(size_t n, size_t size) {
  calls += counting;
  return fails(__builtin_return_address(0)) ? NULL : REAL(calloc)(n, size);
}
void *ALLOC(realloc)(void *p, size_t n) {
  calls += counting;
  return fails(__builtin_return_address(0)) ? NULL : REAL(realloc)(p, n);
}
void ALLOC(free)(void *p) {
  calls += counting && p;
  REAL(free)(p);
}

void alloc_counter_start(void) {
  calls = allocations = failed = 0;
  counting = 1;
}

void alloc_counter_fail_at(long n) { fail_at = n; }

long alloc_counter_failed(void) { return failed; }

long alloc_counter_stop(void) {
  counting = 0;
  return calls;
}

int alloc_counter_live(void) {
  const char *pre = getenv("LD_PRELOAD");
  return !(pre && strstr(pre, "vgpreload"));
}
