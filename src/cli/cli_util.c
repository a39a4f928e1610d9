/*
 * cli_util.c — helpers shared by the subcommands: messages, option matching, reading input,
 * loading a scene with --set overrides, and outputs that appear whole or not at all.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "exec.h"

int cli_exit_code(arch_status status)
{
    switch (status) {
    case ARCH_OK: return CLI_EXIT_OK;
    case ARCH_EINVAL: return CLI_EXIT_USAGE;
    case ARCH_ECVODE: return CLI_EXIT_CVODE;
    case ARCH_ESINGULAR: return CLI_EXIT_SINGULAR;
    case ARCH_ENONFINITE: return CLI_EXIT_NONFINITE;
    case ARCH_ESTEPS: return CLI_EXIT_STEPS;
    case ARCH_EWALL: return CLI_EXIT_WALL;
    case ARCH_ECANCELED: return CLI_EXIT_CANCELED;
    case ARCH_ECONTACT: return CLI_EXIT_CONTACT;
    case ARCH_ENOMEM:
    case ARCH_EINTERNAL:
    case ARCH_STATUS_COUNT: break;
    }
    return CLI_EXIT_INTERNAL;
}

void cli_message(const char *fmt, ...)
{
    va_list ap;
    fputs("archsim: ", stderr);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}

void cli_print_error(const arch_error *err)
{
    size_t n = strlen(err->field);
    const char *detail = err->message[0] ? err->message : arch_strerror(err->code);
    if (n == 0) {
        cli_message("%s", detail);
        return;
    }
    if (strncmp(detail, err->field, n) == 0) {
        detail += n;
        if (*detail == ':')
            ++detail;
        while (*detail == ' ')
            ++detail;
    }
    cli_message("%s: %s", err->field, detail);
}

int cli_option(int argc, char **argv, int *i, const char *name, const char **value)
{
    const char *a = argv[*i];
    size_t n = strlen(name);
    if (strncmp(a, name, n) != 0)
        return 0;
    if (a[n] == '=') {
        *value = a + n + 1;
        return 1;
    }
    if (a[n] != '\0')
        return 0;
    if (*i + 1 >= argc) {
        cli_message("%s needs a value", name);
        return -1;
    }
    *value = argv[++*i];
    return 1;
}

int cli_read_file(const char *path, char **text, size_t *len)
{
    int is_stdin = strcmp(path, "-") == 0;
    FILE *fp = is_stdin ? stdin : fopen(path, "rb");
    char *buf = NULL;
    size_t n = 0, cap = 0;
    int rc = CLI_EXIT_IO;
    *text = NULL;
    *len = 0;
    if (!fp) {
        cli_message("%s: %s", path, strerror(errno));
        return CLI_EXIT_IO;
    }
    if (is_stdin && isatty(STDIN_FILENO))
        cli_message("reading the scene from the terminal; end it with Ctrl-D");
    for (;;) {
        if (cap - n < 4096) {
            size_t ncap = cap ? 2 * cap : 65536;
            char *p = realloc(buf, ncap + 1);
            if (!p) {
                cli_message("%s: out of memory", path);
                rc = CLI_EXIT_INTERNAL;
                goto done;
            }
            buf = p;
            cap = ncap;
        }
        size_t got = fread(buf + n, 1, cap - n, fp);
        n += got;
        if (got == 0)
            break;
    }
    if (ferror(fp)) {
        cli_message("%s: %s", is_stdin ? "stdin" : path, strerror(errno));
        goto done;
    }
    buf[n] = '\0';
    *text = buf;
    *len = n;
    buf = NULL;
    rc = CLI_EXIT_OK;
done:
    free(buf);
    if (!is_stdin)
        fclose(fp);
    return rc;
}

void cli_scene_args_init(cli_scene_args *a)
{
    memset(a, 0, sizeof *a);
    a->src.sets = a->sets;
}

int cli_scene_arg(cli_scene_args *a, const char *cmd, int argc, char **argv, int *i)
{
    const char *value;
    int m;
    if (strcmp(argv[*i], "--defaults") == 0) {
        a->src.defaults = 1;
        return 1;
    }
    if ((m = cli_option(argc, argv, i, "--set", &value)) != 0) {
        if (m < 0)
            return -1;
        if (a->src.n_sets == CLI_MAX_SETS) {
            cli_message("%s: at most %d --set options", cmd, CLI_MAX_SETS);
            return -1;
        }
        a->sets[a->src.n_sets++] = value;
        return 1;
    }
    if (argv[*i][0] == '-' && argv[*i][1] != '\0')
        return 0;
    if (a->src.path) {
        cli_message("%s: more than one scene (%s and %s)", cmd, a->src.path, argv[*i]);
        return -1;
    }
    a->src.path = argv[*i];
    return 1;
}

int cli_scene_args_finish(cli_scene_args *a, const char *cmd)
{
    if (a->src.defaults && a->src.path) {
        cli_message("%s: give a scene or --defaults, not both", cmd);
        return CLI_EXIT_USAGE;
    }
    if (!a->src.defaults && !a->src.path)
        a->src.path = "-";
    return CLI_EXIT_OK;
}

int cli_scene_root(const cli_scene_source *src, json_t **out)
{
    arch_error err;
    char *text = NULL;
    size_t len = 0;
    json_t *root = NULL;
    int rc;
    arch_error_clear(&err);
    *out = NULL;
    if (src->defaults) {
        root = json_object();
        if (!root) {
            cli_message("out of memory");
            return CLI_EXIT_INTERNAL;
        }
    } else {
        rc = cli_read_file(src->path, &text, &len);
        if (rc != CLI_EXIT_OK)
            return rc;
        root = codec_json_parse(text, len, &err);
        free(text);
        if (!root) {
            cli_message("%s: %s", strcmp(src->path, "-") ? src->path : "stdin", err.message);
            return err.code == ARCH_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_USAGE;
        }
    }
    for (size_t i = 0; i < src->n_sets; ++i) {
        if (codec_scene_override(root, src->sets[i], &err) != ARCH_OK) {
            if (err.field[0])
                cli_print_error(&err);
            else
                cli_message("--set: %s", err.message);
            json_decref(root);
            return err.code == ARCH_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_USAGE;
        }
    }
    *out = root;
    return CLI_EXIT_OK;
}

int cli_load_scene(const cli_scene_source *src, arch_scene *sc)
{
    arch_error err;
    json_t *root = NULL;
    arch_error_clear(&err);
    arch_scene_init(sc);
    int rc = cli_scene_root(src, &root);
    if (rc != CLI_EXIT_OK)
        return rc;
    if (codec_scene_from_json(root, sc, &err) != ARCH_OK) {
        rc = err.code == ARCH_ENOMEM ? CLI_EXIT_INTERNAL : CLI_EXIT_USAGE;
        cli_print_error(&err);
    }
    json_decref(root);
    return rc;
}

/* ---------------------------------------------------------------------------------------------
 * Outputs.
 * ------------------------------------------------------------------------------------------- */
int cli_make_dir(const char *dir)
{
    if (mkdir(dir, 0777) == 0 || errno == EEXIST)
        return CLI_EXIT_OK;
    cli_message("cannot create %s: %s", dir, strerror(errno));
    return CLI_EXIT_IO;
}

int cli_output_open(cli_output *out, const char *path)
{
    memset(out, 0, sizeof *out);
    if (!path || strcmp(path, "-") == 0) {
        out->fp = stdout;
        return CLI_EXIT_OK;
    }
    size_t n = strlen(path);
    struct stat st;
    if (stat(path, &st) == 0 && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode)) {
        /* A device or a FIFO: renaming a temporary onto it would replace it by a regular file
         * (as root, /dev/null itself). Nothing partial can be left in such a file anyway. */
        out->direct = 1;
        out->path = malloc(n + 1);
        if (!out->path) {
            cli_message("out of memory");
            return CLI_EXIT_INTERNAL;
        }
        memcpy(out->path, path, n + 1);
        if (!(out->fp = fopen(path, "wb"))) {
            cli_message("%s: %s", path, strerror(errno));
            cli_output_abort(out);
            return CLI_EXIT_IO;
        }
        return CLI_EXIT_OK;
    }
    out->path = malloc(n + 1);
    out->tmp = malloc(n + sizeof ".tmp.XXXXXX");
    if (!out->path || !out->tmp) {
        cli_output_abort(out);
        cli_message("out of memory");
        return CLI_EXIT_INTERNAL;
    }
    memcpy(out->path, path, n + 1);
    snprintf(out->tmp, n + sizeof ".tmp.XXXXXX", "%s.tmp.XXXXXX", path);
    int fd = mkstemp(out->tmp);
    if (fd < 0) {
        cli_message("%s: %s", path, strerror(errno));
        free(out->tmp); /* nothing was created */
        out->tmp = NULL;
        cli_output_abort(out);
        return CLI_EXIT_IO;
    }
    mode_t mask = umask(0); /* mkstemp makes 0600; give the result the usual 0666 & ~umask */
    umask(mask);
    if (fchmod(fd, 0666 & ~mask) != 0 || !(out->fp = fdopen(fd, "wb"))) {
        cli_message("%s: %s", path, strerror(errno));
        close(fd);
        cli_output_abort(out);
        return CLI_EXIT_IO;
    }
    return CLI_EXIT_OK;
}

int cli_output_write(void *user, const char *data, size_t len)
{
    cli_output *out = user;
    if (out->failed)
        return -1;
    if (fwrite(data, 1, len, out->fp) != len) {
        out->failed = 1;
        out->errno_saved = errno;
        return -1;
    }
    return 0;
}

int cli_output_commit(cli_output *out)
{
    const char *name = out->path ? out->path : "stdout";
    if (!out->failed && fflush(out->fp) != 0) {
        out->failed = 1;
        out->errno_saved = errno;
    }
    if (out->path) {
        if (!out->failed && !out->direct && fsync(fileno(out->fp)) != 0) {
            out->failed = 1;
            out->errno_saved = errno;
        }
        int closed = fclose(out->fp);
        out->fp = NULL;
        if (!out->failed && closed != 0) {
            out->failed = 1;
            out->errno_saved = errno;
        }
        if (!out->failed && !out->direct && rename(out->tmp, out->path) != 0) {
            out->failed = 1;
            out->errno_saved = errno;
        }
    }
    int rc = CLI_EXIT_OK;
    if (out->failed) {
        cli_message("%s: %s", name, strerror(out->errno_saved));
        rc = CLI_EXIT_IO;
    } else {
        free(out->tmp); /* renamed: nothing to remove */
        out->tmp = NULL;
    }
    cli_output_abort(out);
    return rc;
}

void cli_output_abort(cli_output *out)
{
    if (!out)
        return;
    if (out->fp && out->fp != stdout)
        fclose(out->fp);
    if (out->tmp)
        unlink(out->tmp);
    free(out->tmp);
    free(out->path);
    out->fp = NULL;
    out->tmp = out->path = NULL;
}

char *cli_key_path(const char *dir, const char *key)
{
    size_t n = strlen(dir) + strlen(key) + sizeof "/.json";
    char *path = malloc(n);
    if (path)
        snprintf(path, n, "%s/%s.json", dir, key);
    return path;
}

int cli_save_result(const char *dir, const char *key, const arch_scene *sc,
                    const arch_result *res)
{
    cli_output out;
    char *path = cli_key_path(dir, key);
    int rc = path ? cli_output_open(&out, path) : CLI_EXIT_INTERNAL;
    if (rc == CLI_EXIT_OK) {
        arch_status wrc = codec_result_write(sc, res, cli_output_write, &out);
        if (wrc == ARCH_OK || wrc == ARCH_EINTERNAL) { /* EINTERNAL: the sink failed, says commit */
            rc = cli_output_commit(&out);
        } else {
            cli_output_abort(&out);
            rc = CLI_EXIT_INTERNAL;
        }
    }
    free(path);
    return rc;
}

/* The CLI's names for the process's one stop flag (exec.h). */
void cli_stop_catch(void)
{
    exec_stop_catch(0);
}

void cli_stop_release(void)
{
    exec_stop_release();
}

int cli_stop_requested(void)
{
    return exec_stop_requested();
}

int cli_stop_progress(void *user, const arch_progress *p)
{
    (void)user;
    (void)p;
    return cli_stop_requested();
}

double cli_monotonic_clock(void *user)
{
    (void)user;
    struct timespec ts;
    if (clock_gettime(CLOCK_MONOTONIC, &ts) != 0)
        return 0.0;
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
