/*
 * cmd_scene.c — `archsim scene` (the scene as used, its canonical text or its cache key) and
 * `archsim fields` (the field table; --markdown writes the table in docs/scene.md).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"


static const char scene_usage[] =
    "usage: archsim scene [SCENE.json|-] [--defaults] [--set path=value ...] [--canonical|--key]\n"
    "  Print the scene as the engine would use it: every field, defaults filled, validated.\n"
    "  --canonical prints the canonical text (sorted, compact, shortest numbers), --key the cache\n"
    "  key (docs/cache.md). Without SCENE the scene is read from stdin.\n";

static const char fields_usage[] =
    "usage: archsim fields [--markdown]\n"
    "  Print every scene field: path, type, default, valid range, unit and meaning.\n";

int cli_cmd_scene(int argc, char **argv)
{
    cli_scene_args args;
    int canonical = 0, key = 0, rc;
    cli_scene_args_init(&args);
    for (int i = 1; i < argc; ++i) {
        int m;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(scene_usage, stdout);
            return CLI_EXIT_OK;
        } else if (strcmp(argv[i], "--canonical") == 0) {
            canonical = 1;
        } else if (strcmp(argv[i], "--key") == 0) {
            key = 1;
        } else if ((m = cli_scene_arg(&args, "scene", argc, argv, &i)) != 0) {
            if (m < 0)
                return CLI_EXIT_USAGE;
        } else {
            cli_message("scene: unknown option %s\n%s", argv[i], scene_usage);
            return CLI_EXIT_USAGE;
        }
    }
    if (canonical && key) {
        cli_message("scene: --canonical and --key exclude each other");
        return CLI_EXIT_USAGE;
    }
    if ((rc = cli_scene_args_finish(&args, "scene")) != CLI_EXIT_OK)
        return rc;

    arch_scene sc;
    if ((rc = cli_load_scene(&args.src, &sc)) != CLI_EXIT_OK)
        return rc;
    char *text = NULL;
    char hex[65];
    if (key) {
        if (codec_cache_key(&sc, NULL, hex) == ARCH_OK)
            printf("%s\n", hex);
        else
            rc = CLI_EXIT_INTERNAL;
    } else {
        if (canonical) {
            text = codec_scene_canonical(&sc);
        } else {
            json_t *v = codec_scene_to_json(&sc);
            text = codec_dumps(v, 2, 0);
            json_decref(v);
        }
        if (text)
            printf("%s\n", text);
        else
            rc = CLI_EXIT_INTERNAL;
    }
    if (rc == CLI_EXIT_INTERNAL)
        cli_message("out of memory");
    else if (fflush(stdout) != 0)
        rc = CLI_EXIT_IO;
    free(text);
    arch_scene_fini(&sc);
    return rc;
}

/* Default and range of a field as text: 18 and (0, 100]; "nonlocal" and nonlocal, local. */
static void describe(const arch_field *f, char *def, size_t dcap, char *range, size_t rcap,
                     int markdown)
{
    char lo[CODEC_REAL_MAX], hi[CODEC_REAL_MAX];
    switch (f->type) {
    case ARCH_FIELD_REAL:
    case ARCH_FIELD_COUNT:
        codec_format_real(f->def, def);
        codec_format_real(f->min, lo);
        codec_format_real(f->max, hi);
        snprintf(range, rcap, "%s%s, %s]", f->min_open ? "(" : "[", lo, hi);
        break;
    case ARCH_FIELD_ENUM: {
        size_t used = 0;
        snprintf(def, dcap, markdown ? "`%s`" : "%s", f->names[(int)f->def]);
        range[0] = '\0';
        for (int i = 0; f->names[i] && used < rcap; ++i) {
            int w = snprintf(range + used, rcap - used, markdown ? "%s`%s`" : "%s%s",
                             i ? ", " : "", f->names[i]);
            used += w > 0 ? (size_t)w : 0;
        }
        break;
    }
    case ARCH_FIELD_BOOL:
        snprintf(def, dcap, "%s", f->def != 0 ? "true" : "false");
        snprintf(range, rcap, "true, false");
        break;
    }
}

/* Markdown cell text: '|' escaped. */
static void put_cell(const char *s)
{
    for (; *s; ++s) {
        if (*s == '|')
            fputc('\\', stdout);
        fputc(*s, stdout);
    }
}

int cli_cmd_fields(int argc, char **argv)
{
    int markdown = 0;
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--markdown") == 0) {
            markdown = 1;
        } else if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(fields_usage, stdout);
            return CLI_EXIT_OK;
        } else {
            cli_message("fields: unexpected argument %s\n%s", argv[i], fields_usage);
            return CLI_EXIT_USAGE;
        }
    }
    size_t n;
    const arch_field *f = arch_scene_fields(&n);
    char def[64], range[256];
    if (markdown) {
        printf("| path | type | default | range | unit | meaning |\n");
        printf("| --- | --- | --- | --- | --- | --- |\n");
    } else {
        printf("%-26s %-5s %-10s %-28s %s\n", "PATH", "TYPE", "DEFAULT", "RANGE", "UNIT");
    }
    for (size_t i = 0; i < n; ++i) {
        describe(&f[i], def, sizeof def, range, sizeof range, markdown);
        if (markdown) {
            printf("| `%s` | %s | %s | ", f[i].path, codec_field_type_name(f[i].type), def);
            put_cell(range);
            fputs(" | ", stdout);
            put_cell(f[i].unit[0] ? f[i].unit : "-");
            fputs(" | ", stdout);
            put_cell(f[i].doc);
            fputs(" |\n", stdout);
        } else {
            printf("%-26s %-5s %-10s %-28s %s\n    %s\n", f[i].path, codec_field_type_name(f[i].type), def,
                   range, f[i].unit, f[i].doc);
        }
    }
    return fflush(stdout) == 0 ? CLI_EXIT_OK : CLI_EXIT_IO;
}
