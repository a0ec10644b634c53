/* alloc_counter.h - heap calls counted between start and stop (alloc_counter.c). */
#ifndef FDI_ALLOC_COUNTER_H
#define FDI_ALLOC_COUNTER_H

void alloc_counter_start(void);
long alloc_counter_stop(void); /* calls since start */
/* From the next start on, the n-th allocation (malloc, calloc or realloc; 1 the first) that the
 * executable's own code makes returns NULL, once; 0: none fails. How many failed since start:
 * alloc_counter_failed(). */
void alloc_counter_fail_at(long n);
long alloc_counter_failed(void);
/* 0 under valgrind, which replaces the allocator in the executable too: nothing is counted. */
int alloc_counter_live(void);

#endif
