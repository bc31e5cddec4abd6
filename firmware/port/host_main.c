/* host_main.h */
#define _POSIX_C_SOURCE 200809L
#include "host_main.h"

#include <signal.h>

static volatile sig_atomic_t g_stop;

static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
}

void host_stop_install(void)
{
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    signal(SIGPIPE, SIG_IGN);
}

int host_stop_requested(void)
{
    return g_stop != 0;
}
