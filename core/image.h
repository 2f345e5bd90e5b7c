/* image.h: the interleaved float image every reader fills and every writer
 * takes, apart from the readers and writers themselves (io.h), so that they
 * depend on it and not on each other.
 *
 * Images are caller-owned values: st_image_alloc fills one, st_image_free
 * frees its pixels (an image freed or never allocated may be freed again).
 * Plain functions of their arguments; thread-safe.
 */
#ifndef ST_IMAGE_H
#define ST_IMAGE_H

#include <stdbool.h>
#include <stdint.h>

#include "map.h"

#define ST_IMAGE_MAX_CHANNELS 16

/* An interleaved float image. A reader names its channels: the EXR's own
 * names; Y (grey), Y A, R G B or R G B A for the other formats. */
typedef struct st_image {
    int w, h, nch;
    float *px; /* w * h * nch */
    /* `pad` more channels after the nch that px holds: named
     * names[nch .. nch+pad), all +0, and not stored. A writer writes them
     * as zeros (a map that stores fewer channels than the RGBA it is
     * written as); st_exr_read_map leaves them out of px where the file's
     * strataChannels says they are zero, and checks that they are. */
    int pad;
    /* writers: the EXR attribute strataChannels (0: none), the channels a
     * map's texels need (1, 2 or 4), which lets st_exr_read_map read fewer */
    int need;
    char names[ST_IMAGE_MAX_CHANNELS][32];
    int bits;      /* source bits per sample for PNG/TGA (8 or 16); 32/16 for EXR */
    float depth;   /* EXR attribute strataDepth, or 0 when absent */
    int tile_size; /* EXR attribute strataTileSize, or 0 when absent */
    st_units units; /* EXR attributes strataSourceAt0/At1 (map.h) */
    /* EXR attribute strataSourceValues: the values are in those source
     * units (export --units source), not heights in [0,1] */
    bool source_values;
    /* writers: the EXR attribute strataOrigin (NULL: none), where the work
     * in the editor's recovery file is saved */
    const char *origin;
    /* GeoTIFF tags in strata's text form (st_geo_valid, io.h), or NULL: the
     * TIFF reader and the EXR reader (attribute strataGeoTIFF) allocate it
     * and st_image_free frees it; a writer is handed the map's, borrowed,
     * and clears it before any st_image_free */
    char *geo;
    /* what a reader tells the import (never needed by writers) */
    double unit;      /* file values per stored value: 255, 65535.. for unsigned
                       * integers (stored as code / max), 0 or 1 otherwise */
    char sample[16];  /* "8-bit", "16-bit", "half", "float32", "int16", ... */
    char note[200];   /* what the reader skipped or left uninterpreted, or "" */
    bool has_nodata;  /* a no-data value (TIFF GDAL_NODATA), stored units */
    float nodata;
} st_image;

void st_image_free(st_image *img);

/* The 16-bit code every integer writer (PNG16, RAW16, 16-bit TIFF) stores
 * for a value: clamped to [0,1] (NaN to 0), times 65535, rounded half up. */
static inline uint16_t st_code16(float v)
{
    v = v > 0.0f ? v : 0.0f;
    v = v < 1.0f ? v : 1.0f;
    return (uint16_t)(v * 65535.0f + 0.5f);
}

/* The index of the channel called `name`, or -1. */
int st_image_channel(const st_image *img, const char *name);

/* Names the four channels of an image R, G, B, A. */
void st_image_name_rgba(st_image *img);

/* Names 1 to 4 channels by the layout of an image file: Y; Y, A; R, G, B;
 * R, G, B, A. */
void st_image_name_layout(st_image *img);

/* Allocates an image; ST_ERR_LIMIT past ST_MAX_DIM, ST_ERR_NOMEM. */
int st_image_alloc(st_image *img, int w, int h, int nch);

#endif
