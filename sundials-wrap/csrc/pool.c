/* A second thread for the kernels of large systems (kernels.h states the
 * contract). One pool belongs to one integrator (sundials-wrap's Context);
 * while the integrator runs, the pool is the calling thread's current one,
 * and the kernels split their loops in two halves with gs_par2: the caller
 * runs half 0, the pool's worker half 1. Each half does the same
 * operations as the loop it came from, so the results do not depend on
 * whether the halves ran on one thread or two.
 *
 * The worker spins for a while after each job (a step of a large system
 * calls the kernels back to back), then sleeps on a futex until the next.
 * Whichever thread comes first takes half 1 (an atomic claim): when the
 * worker is slow to start, the caller runs both halves rather than wait. */
#include <linux/futex.h>
#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <sys/syscall.h>
#include <unistd.h>
#if defined(__x86_64__)
#include <xmmintrin.h>
#endif

#include "kernels.h"
#include "kernels_internal.h"

/* How a thread waits for the other: SPIN_PAUSES pauses first (12 ns each
 * on the Intel Xeon measured: about 24 us, within which the halves of a
 * large system's loop finish of each other on two free cores), then it
 * yields its core between checks, so that on a busy or single core the
 * other thread gets to run; the worker, after SPIN_YIELDS yields (a few
 * ms on an idle core, well past the gaps between the kernels of a step),
 * sleeps on a futex until the next job. */
#define SPIN_PAUSES 2000
#define SPIN_YIELDS 4000

struct GsPool {
  pthread_t thread;
  int started, failed;
  int busy; /* a job is in flight (set by the owner thread only) */
  void (*fn)(void *, int);
  void *ctx;
  unsigned fp; /* the caller's floating-point mode (gs_fp_mode), for the worker */
  _Atomic unsigned gen;   /* jobs posted */
  _Atomic unsigned claim; /* the last job whose half 1 a thread took */
  _Atomic unsigned done;  /* the last job whose half 1 the worker finished */
  _Atomic int sleeping;
  _Atomic int quit;
};

static __thread GsPool *current;

static inline void cpu_pause(void) {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

static void futex_wait(_Atomic unsigned *addr, unsigned val) {
  syscall(SYS_futex, (unsigned *)addr, FUTEX_WAIT_PRIVATE, val, NULL, NULL, 0);
}

static void futex_wake(_Atomic unsigned *addr) {
  syscall(SYS_futex, (unsigned *)addr, FUTEX_WAKE_PRIVATE, 1, NULL, NULL, 0);
}

static void *worker(void *arg) {
  GsPool *q = arg;
  unsigned seen = 0;
  for (;;) {
    unsigned g;
    int spins = 0;
    while ((g = atomic_load_explicit(&q->gen, memory_order_acquire)) == seen) {
      if (++spins < SPIN_PAUSES) {
        cpu_pause();
        continue;
      }
      if (spins < SPIN_PAUSES + SPIN_YIELDS) {
        sched_yield();
        continue;
      }
      /* The caller stores gen before it reads sleeping (both sequentially
       * consistent), so either this load sees the new job or the caller
       * sees sleeping and wakes us; a wake before the wait makes the wait
       * return at once, since gen no longer equals seen. */
      atomic_store(&q->sleeping, 1);
      if (atomic_load(&q->gen) == seen) futex_wait(&q->gen, seen);
      atomic_store(&q->sleeping, 0);
      spins = 0;
    }
    seen = g;
    if (atomic_load_explicit(&q->quit, memory_order_acquire)) return NULL;
    /* Half 1 of job g, unless the caller took it (it does when it finishes
     * half 0 first, the worker having been slow to start). */
    unsigned expect = g - 1;
    if (!atomic_compare_exchange_strong(&q->claim, &expect, g)) continue;
    if (gs_fp_mode() != q->fp) gs_fp_restore(q->fp);
    q->fn(q->ctx, 1);
    atomic_store_explicit(&q->done, g, memory_order_release);
  }
}

/* MXCSR's flush-to-zero (bit 15) and denormals-are-zero (bit 6). */
#define FTZ_DAZ 0x8040u

unsigned gs_fp_mode(void) {
#if defined(__x86_64__)
  return _mm_getcsr();
#else
  return 0;
#endif
}

void gs_fp_restore(unsigned mode) {
#if defined(__x86_64__)
  _mm_setcsr(mode);
#else
  (void)mode;
#endif
}

unsigned gs_flush_subnormals(void) {
  unsigned prev = gs_fp_mode();
#if defined(__x86_64__)
  _mm_setcsr(prev | FTZ_DAZ);
#endif
  return prev;
}

GsPool *gs_pool_new(void) { return calloc(1, sizeof(GsPool)); }

void gs_pool_free(GsPool *q) {
  if (q == NULL) return;
  if (current == q) current = NULL;
  if (q->started) {
    atomic_store_explicit(&q->quit, 1, memory_order_release);
    atomic_fetch_add(&q->gen, 1);
    futex_wake(&q->gen);
    pthread_join(q->thread, NULL);
  }
  free(q);
}

GsPool *gs_pool_enter(GsPool *q) {
  GsPool *prev = current;
  current = q;
  return prev;
}

void gs_pool_leave(GsPool *prev) { current = prev; }

int gs_pool_threads(void) {
  GsPool *q = current;
  return (q != NULL && !q->failed && !q->busy) ? 2 : 1;
}

void gs_par2(void (*fn)(void *ctx, int half), void *ctx) {
  GsPool *q = current;
  if (q == NULL || q->failed || q->busy) {
    /* No pool, no thread, or called from inside a job: in turn. */
    fn(ctx, 0);
    fn(ctx, 1);
    return;
  }
  if (!q->started) {
    if (pthread_create(&q->thread, NULL, worker, q) != 0) {
      q->failed = 1;
      fn(ctx, 0);
      fn(ctx, 1);
      return;
    }
    q->started = 1;
  }
  q->busy = 1;
  q->fn = fn;
  q->ctx = ctx;
  q->fp = gs_fp_mode();
  unsigned g = atomic_load_explicit(&q->gen, memory_order_relaxed) + 1;
  atomic_store(&q->gen, g);
  if (atomic_load(&q->sleeping)) futex_wake(&q->gen);
  fn(ctx, 0);
  /* The worker has not started half 1 (descheduled, or asleep): run it
   * here rather than wait for it. */
  unsigned expect = g - 1;
  if (atomic_compare_exchange_strong(&q->claim, &expect, g)) {
    fn(ctx, 1);
    q->busy = 0;
    return;
  }
  long spins = 0;
  while (atomic_load_explicit(&q->done, memory_order_acquire) != g) {
    if (++spins < SPIN_PAUSES)
      cpu_pause();
    else
      sched_yield();
  }
  q->busy = 0;
}

/* Where a loop over n elements splits (a multiple of 8, so that both halves
 * start on a 64-byte boundary of an aligned array). */
sunindextype gs_half(sunindextype n) { return (n / 2) & ~(sunindextype)7; }

typedef struct {
  void (*range)(void *, sunindextype, sunindextype, int);
  void *ctx;
  sunindextype n;
} SplitJob;

static void split_half(void *p, int half) {
  SplitJob *j = p;
  sunindextype h = gs_half(j->n);
  j->range(j->ctx, half ? h : 0, half ? j->n : h, half);
}

int gs_split(sunindextype n, void (*range)(void *ctx, sunindextype lo, sunindextype hi, int half), void *ctx) {
  if (n < GS_PAR_MIN) {
    range(ctx, 0, n, 0);
    return 0;
  }
  SplitJob j = {range, ctx, n};
  gs_par2(split_half, &j);
  return 1;
}
