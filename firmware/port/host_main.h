/* What every host binary on the bus shares (biped-fw, can-uart-bridge,
 * biped-gateway): the exit codes that mean the same in each, and the stop
 * that SIGINT and SIGTERM ask for, honoured between frames so that every
 * file is closed whole. */
#ifndef BIPED_PORT_HOST_MAIN_H
#define BIPED_PORT_HOST_MAIN_H

#ifdef __cplusplus
extern "C" {
#endif

#define HOST_EXIT_IO 1        /* bus I/O error */
#define HOST_EXIT_USAGE 2     /* bad arguments (the message names the fix) */
#define HOST_EXIT_NO_CAN 3    /* no usable CAN interface */

/* SIGINT and SIGTERM set the stop flag; SIGPIPE is ignored (a peer gone is
 * an error return, not a death). */
void host_stop_install(void);
int host_stop_requested(void);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_PORT_HOST_MAIN_H */
