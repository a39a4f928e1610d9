/*
 * render_svg.c — the SVG element writer and the colour maps (contract in render_svg.h).
 *
 * DESIGN. The writer knows SVG's syntax (the envelope, element and attribute layout, escaping)
 * and nothing about what is drawn; each picture decides its coordinates, precision and styles
 * through the attribute format. Colour maps are control points interpolated linearly in RGB.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "render_svg.h"

void render_svg_begin(codec_buf *b, double width, double height, double font_size)
{
    codec_buf_printf(b,
                     "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"%.0f\" "
                     "height=\"%.0f\" viewBox=\"0 0 %.0f %.0f\" font-family=\"sans-serif\" "
                     "font-size=\"%g\">\n",
                     width, height, width, height, font_size);
    codec_buf_printf(b, "<rect x=\"0\" y=\"0\" width=\"%.0f\" height=\"%.0f\" fill=\"white\"/>\n",
                     width, height);
}

void render_svg_end(codec_buf *b)
{
    codec_buf_puts(b, "</svg>\n");
}

/* "<name" and, when the format is not empty, a space and the formatted attributes. */
static void open_tag(codec_buf *b, const char *name, const char *attr_fmt, va_list ap)
{
    codec_buf_putc(b, '<');
    codec_buf_puts(b, name);
    if (!attr_fmt[0])
        return;
    codec_buf_putc(b, ' ');
    codec_buf_vprintf(b, attr_fmt, ap);
}

static void close_el(codec_buf *b, const char *name, const char *content, int escape)
{
    if (!content) {
        codec_buf_puts(b, "/>\n");
        return;
    }
    codec_buf_putc(b, '>');
    if (escape)
        render_svg_put_escaped(b, content);
    else
        codec_buf_puts(b, content);
    codec_buf_puts(b, "</");
    codec_buf_puts(b, name);
    codec_buf_puts(b, ">\n");
}

void render_svg_el(codec_buf *b, const char *name, const char *markup, const char *attr_fmt, ...)
{
    va_list ap;
    va_start(ap, attr_fmt);
    open_tag(b, name, attr_fmt, ap);
    va_end(ap);
    close_el(b, name, markup, 0);
}

void render_svg_el_text(codec_buf *b, const char *name, const char *text, const char *attr_fmt,
                        ...)
{
    va_list ap;
    va_start(ap, attr_fmt);
    open_tag(b, name, attr_fmt, ap);
    va_end(ap);
    close_el(b, name, text ? text : "", 1);
}

void render_svg_open(codec_buf *b, const char *name, const char *attr_fmt, ...)
{
    va_list ap;
    va_start(ap, attr_fmt);
    open_tag(b, name, attr_fmt, ap);
    va_end(ap);
    codec_buf_puts(b, ">\n");
}

void render_svg_close(codec_buf *b, const char *name)
{
    codec_buf_puts(b, "</");
    codec_buf_puts(b, name);
    codec_buf_puts(b, ">\n");
}

void render_svg_polyline_begin(codec_buf *b, const char *attr_fmt, ...)
{
    va_list ap;
    va_start(ap, attr_fmt);
    open_tag(b, "polyline", attr_fmt, ap);
    va_end(ap);
    codec_buf_puts(b, " points=\"");
}

void render_svg_point(codec_buf *b, double x, double y)
{
    codec_buf_printf(b, "%.2f,%.2f ", x, y);
}

void render_svg_polyline_end(codec_buf *b)
{
    codec_buf_puts(b, "\"/>\n");
}

void render_svg_put_escaped(codec_buf *b, const char *text)
{
    for (const char *p = text; *p; ++p) {
        switch (*p) {
        case '&':
            codec_buf_puts(b, "&amp;");
            break;
        case '<':
            codec_buf_puts(b, "&lt;");
            break;
        case '>':
            codec_buf_puts(b, "&gt;");
            break;
        case '"':
            codec_buf_puts(b, "&quot;");
            break;
        case '\'':
            codec_buf_puts(b, "&#39;");
            break;
        default:
            codec_buf_putc(b, *p);
        }
    }
}

static void colour(const double (*cp)[3], size_t n, double v, char out[8])
{
    v = !(v >= 0.0) ? 0.0 : v > 1.0 ? 1.0 : v;
    double u = v * (double)(n - 1);
    size_t k = (size_t)u;
    if (k >= n - 1)
        k = n - 2;
    double w = u - (double)k;
    int rgb[3];
    for (int c = 0; c < 3; ++c)
        rgb[c] = (int)lround((1.0 - w) * cp[k][c] + w * cp[k + 1][c]);
    snprintf(out, 8, "#%02x%02x%02x", rgb[0], rgb[1], rgb[2]);
}

void render_svg_sequential(double v, char out[8])
{
    static const double cp[5][3] = {
        {68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
    colour(cp, 5, v, out);
}

void render_svg_diverging(double v, char out[8])
{
    static const double cp[5][3] = {
        {33, 102, 172}, {146, 197, 222}, {247, 247, 247}, {244, 165, 130}, {178, 24, 43}};
    colour(cp, 5, 0.5 * (v + 1.0), out);
}
