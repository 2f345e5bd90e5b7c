#include "image.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "alloc.h"
#include "result.h"

void st_image_name_rgba(st_image *img)
{
    static const char names[4][2] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; c++)
        memcpy(img->names[c], names[c], 2);
}

void st_image_name_layout(st_image *img)
{
    static const char *const layouts[5] = {"", "Y", "YA", "RGB", "RGBA"};
    const char *l = img->nch >= 1 && img->nch <= 4 ? layouts[img->nch] : "";
    for (int c = 0; l[c]; c++) {
        img->names[c][0] = l[c];
        img->names[c][1] = '\0';
    }
}

int st_image_channel(const st_image *img, const char *name)
{
    for (int c = 0; c < img->nch + img->pad; c++)
        if (!strcmp(img->names[c], name))
            return c;
    return -1;
}

void st_image_free(st_image *img)
{
    if (!img)
        return;
    free(img->px);
    free(img->geo);
    img->px = NULL;
    img->geo = NULL;
    img->pad = 0;
    img->w = img->h = img->nch = 0;
}

int st_image_alloc(st_image *img, int w, int h, int nch)
{
    memset(img, 0, sizeof *img);
    if (w < 1 || h < 1 || w > ST_MAX_DIM || h > ST_MAX_DIM || nch < 1 ||
        nch > ST_IMAGE_MAX_CHANNELS)
        return st_fail(ST_ERR_LIMIT, "image size %dx%dx%d is outside the limits", w, h, nch);
    size_t n = (size_t)w * (size_t)h * (size_t)nch;
    img->px = st_calloc(n, sizeof(float));
    if (!img->px) {
        char what[80];
        snprintf(what, sizeof what, "%s %dx%d image in %d channel%s", st_a(w), w, h, nch,
                 nch == 1 ? "" : "s");
        return st_memory_fail(n * sizeof(float), what);
    }
    img->w = w;
    img->h = h;
    img->nch = nch;
    return ST_OK;
}
