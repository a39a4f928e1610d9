/*
 * dbpool.c — a fixed set of store connections lent to libmicrohttpd's threads, one per request
 * (a store handle is not thread-safe; see store.h). Sized to the HTTP thread count, so a borrow
 * waits only if a handler forgot to return one — which would be a bug, not load.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <string.h>

#include "srv.h"

int srv_dbpool_init(srv_dbpool *p, const char *path, size_t n, store_error *err)
{
    memset(p, 0, sizeof *p);
    pthread_mutex_init(&p->mu, NULL);
    pthread_cond_init(&p->cv, NULL);
    p->conns = calloc(n, sizeof *p->conns);
    p->free = calloc(n, sizeof *p->free);
    if (!p->conns || !p->free) {
        if (err) {
            err->code = STORE_ENOMEM;
            err->sqlite_rc = 0;
            strcpy(err->message, "connection pool: out of memory");
        }
        srv_dbpool_fini(p);
        return -1;
    }
    for (size_t i = 0; i < n; ++i) {
        store_config cfg = {.path = path};
        if (store_open(&cfg, &p->conns[i], err) != STORE_OK) {
            srv_dbpool_fini(p);
            return -1;
        }
        p->n = i + 1;
        p->free[p->n_free++] = p->conns[i];
    }
    return 0;
}

void srv_dbpool_fini(srv_dbpool *p)
{
    if (!p)
        return;
    for (size_t i = 0; p->conns && i < p->n; ++i)
        store_close(p->conns[i]);
    free(p->conns);
    free(p->free);
    pthread_cond_destroy(&p->cv);
    pthread_mutex_destroy(&p->mu);
    memset(p, 0, sizeof *p);
}

store *srv_dbpool_borrow(srv_dbpool *p)
{
    pthread_mutex_lock(&p->mu);
    while (p->n_free == 0)
        pthread_cond_wait(&p->cv, &p->mu);
    store *st = p->free[--p->n_free];
    pthread_mutex_unlock(&p->mu);
    return st;
}

void srv_dbpool_return(srv_dbpool *p, store *st)
{
    pthread_mutex_lock(&p->mu);
    p->free[p->n_free++] = st;
    pthread_cond_signal(&p->cv);
    pthread_mutex_unlock(&p->mu);
}
