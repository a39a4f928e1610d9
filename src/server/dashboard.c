/*
 * dashboard.c — GET / : the dashboard page and its three assets (script, style sheet, icon;
 * src/server/dashboard/, compiled into archsimd by cmake/embed_assets.cmake; docs/dashboard.md).
 * They are public — the page carries no data; its API calls carry the token the user types —
 * and every one is sent with a Content-Security-Policy that allows only this origin's script,
 * style and API, and blob: images (the plots, fetched with the token and shown from memory).
 */
#define _POSIX_C_SOURCE 200809L
#include <stdlib.h>
#include <string.h>

#include "srv.h"

extern const unsigned char srv_asset_index_html[], srv_asset_dashboard_js[],
    srv_asset_dashboard_css[], srv_asset_favicon_svg[];
extern const size_t srv_asset_index_html_len, srv_asset_dashboard_js_len,
    srv_asset_dashboard_css_len, srv_asset_favicon_svg_len;

/* No inline script or style, no eval, nothing from another origin; no framing, no form
 * posts (the page submits with fetch), no <base>. */
static const char dashboard_csp[] =
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' blob:; "
    "connect-src 'self'; form-action 'none'; base-uri 'none'; frame-ancestors 'none'";

static const struct {
    const char *path, *type;
    const unsigned char *body;
    const size_t *len;
} assets[] = {
    {"/", "text/html; charset=utf-8", srv_asset_index_html, &srv_asset_index_html_len},
    {"/dashboard.js", "text/javascript; charset=utf-8", srv_asset_dashboard_js,
     &srv_asset_dashboard_js_len},
    {"/dashboard.css", "text/css; charset=utf-8", srv_asset_dashboard_css,
     &srv_asset_dashboard_css_len},
    {"/favicon.svg", "image/svg+xml", srv_asset_favicon_svg, &srv_asset_favicon_svg_len},
};

static int asset_index(const char *path)
{
    for (size_t i = 0; i < sizeof assets / sizeof assets[0]; ++i)
        if (strcmp(path, assets[i].path) == 0)
            return (int)i;
    return -1;
}

int srv_dashboard_path(const char *path)
{
    return asset_index(path) >= 0;
}

void srv_api_dashboard(const srv_request *req, srv_reply *reply)
{
    int i = asset_index(req->path);
    if (i < 0) {
        srv_reply_error(reply, SRV_E_NOT_FOUND, "path", "no such resource");
        return;
    }
    if (!srv_method_ok(req, SRV_M_GET, reply))
        return;
    srv_query q;
    if (srv_query_parse(req, srv_no_args, &q, reply) != 0)
        return;
    size_t n = *assets[i].len;
    char *body = malloc(n ? n : 1);
    if (!body) {
        srv_reply_error(reply, SRV_E_INTERNAL, NULL, "out of memory");
        return;
    }
    memcpy(body, assets[i].body, n);
    reply->status = 200;
    reply->body = body;
    reply->len = n;
    reply->content_type = assets[i].type;
    reply->csp = dashboard_csp;
}
