/*
 * archsimd.h — the public entry point of the archsimd daemon (src/server), for the archsimd
 * binary and `archsim serve`. Everything else in src/server is internal (srv.h).
 */
#ifndef ARCHSIMD_H
#define ARCHSIMD_H

/* The whole daemon: parses argv (argv[0] is the program name; flags in docs/service.md), runs
 * until SIGINT or SIGTERM, and returns the process exit status (0 after a clean signal
 * shutdown, 2 on bad flags, 1 when start-up failed). Call once per process. */
int srv_main(int argc, char **argv);

#endif /* ARCHSIMD_H */
