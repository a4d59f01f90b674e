// What this machine gives any program: benchmarks/machine_floor.py compiles and runs this.
//
//   machine_floor compute MODE CYCLES PERIOD_US REPS CPU PRIORITY
//     times a fixed computation (REPS passes over a 32 KiB array, about the loop step's size and
//     time) once per period on CPU at SCHED_FIFO PRIORITY, MODE: hot (back to back, no wait),
//     sleep (clock_nanosleep to the period's absolute deadline, as the runner and cyclictest
//     wait), spin (a busy wait to it, so that the CPU never idles). Prints one JSON line of the
//     computation's percentiles in us.
//   machine_floor pause
//     a loop of the pause instruction forever: a neighbour that keeps its CPU busy while using
//     almost none of a core's execution units.
#define _GNU_SOURCE
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

static double work_area[4096];

static long long now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec * 1000000000LL + t.tv_nsec;
}

static double work(int reps) {
  double sum = 0;
  for (int r = 0; r < reps; ++r)
    for (int i = 0; i < 4096; i += 8) {  // a cache line a step
      work_area[i] = work_area[i] * 0.999 + 1e-3;
      sum += work_area[i];
    }
  return sum;
}

static int by_value(const void* a, const void* b) {
  const double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

static int usage(void) {
  fprintf(stderr,
          "usage: machine_floor compute hot|sleep|spin CYCLES PERIOD_US REPS CPU PRIORITY | "
          "machine_floor pause\n");
  return 2;
}

int main(int argc, char** argv) {
  if (argc == 2 && strcmp(argv[1], "pause") == 0)
    for (;;) __builtin_ia32_pause();
  if (argc != 8 || strcmp(argv[1], "compute") != 0) return usage();
  const char* mode = argv[2];
  const int cycles = atoi(argv[3]), reps = atoi(argv[5]), cpu = atoi(argv[6]),
            priority = atoi(argv[7]);
  const long long period = atoll(argv[4]) * 1000LL;
  const int sleeping = strcmp(mode, "sleep") == 0, spinning = strcmp(mode, "spin") == 0;
  if (!(sleeping || spinning || strcmp(mode, "hot") == 0) || cycles < 1000 || period <= 0 ||
      reps < 1)
    return usage();
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  struct sched_param sp = {.sched_priority = priority};
  if (sched_setaffinity(0, sizeof set, &set) != 0 || sched_setscheduler(0, SCHED_FIFO, &sp) != 0 ||
      mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    perror("machine_floor: CPU, SCHED_FIFO or mlockall refused");
    return 2;
  }
  double* us = calloc((size_t)cycles, sizeof *us);  // written now: no page fault in a timed step
  if (us == NULL) return 2;
  memset(us, 0, (size_t)cycles * sizeof *us);
  volatile double sink = 0;
  long long deadline = now_ns() + period;
  for (int k = 0; k < cycles; ++k) {
    if (sleeping) {
      const struct timespec t = {deadline / 1000000000LL, deadline % 1000000000LL};
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, NULL);
    } else if (spinning) {
      while (now_ns() < deadline) {
      }
    }
    const long long start = now_ns();
    sink += work(reps);
    const long long end = now_ns();
    us[k] = (double)(end - start) * 1e-3;
    deadline += period;
    if (end > deadline) deadline = end + period / 2;  // after a stall, no burst of catching up
  }
  qsort(us, (size_t)cycles, sizeof *us, by_value);
  printf(
      "{\"mode\": \"%s\", \"cycles\": %d, \"p50\": %.2f, \"p99\": %.2f, \"p999\": %.2f, \"max\": "
      "%.2f}\n",
      mode, cycles, us[cycles / 2], us[(int)(cycles * 0.99)], us[(int)(cycles * 0.999)],
      us[cycles - 1]);
  return 0;
}
