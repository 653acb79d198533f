/*
 * The C ABI end to end, as an app would call it: replays a synthetic session written by
 * `cargo run -p ardet-ffi --example export_session -- EXPORT.txt` through ardet.h and checks
 * every upright view and every result against the Rust pipeline's, an NV12 frame's upright
 * image against the Rust warp's hash, the map's save and load, and the error paths.
 * `bash scripts/test-ffi` builds it with the system C compiler and runs it under valgrind.
 *
 * usage: ffi_test EXPORT.txt SCRATCH_DIR
 */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ardet.h"

static int failures = 0;

#define CHECK(cond, ...)                                      \
    do {                                                      \
        if (!(cond)) {                                        \
            fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__); \
            fprintf(stderr, __VA_ARGS__);                     \
            fprintf(stderr, "\n");                            \
            failures++;                                       \
        }                                                     \
    } while (0)

static FILE *in;

static void token(char *buf, size_t n) {
    if (fscanf(in, "%63s", buf) != 1 || strlen(buf) + 1 > n) {
        fprintf(stderr, "FAIL: export file ends early\n");
        exit(2);
    }
}

static void expect(const char *word) {
    char buf[64];
    token(buf, sizeof buf);
    if (strcmp(buf, word) != 0) {
        fprintf(stderr, "FAIL: export file has '%s' where '%s' belongs\n", buf, word);
        exit(2);
    }
}

static uint64_t u64(void) {
    char buf[64];
    token(buf, sizeof buf);
    return strtoull(buf, NULL, 10);
}

static float f32(void) {
    char buf[64];
    token(buf, sizeof buf);
    uint32_t bits = (uint32_t)strtoul(buf, NULL, 16);
    float v;
    memcpy(&v, &bits, sizeof v);
    return v;
}

static double f64(void) {
    char buf[64];
    token(buf, sizeof buf);
    uint64_t bits = strtoull(buf, NULL, 16);
    double v;
    memcpy(&v, &bits, sizeof v);
    return v;
}

static uint64_t hex64(void) {
    char buf[64];
    token(buf, sizeof buf);
    return strtoull(buf, NULL, 16);
}

/* The Rust side computes from the same inputs with the same code: equal to the last bit,
 * with a 1e-9 relative margin so that a future compiler's contraction cannot fail the test. */
static int close_to(double a, double b) {
    return fabs(a - b) <= 1e-9 * fmax(1.0, fabs(b));
}

static uint64_t fnv1a(const uint8_t *p, size_t n) {
    uint64_t h = 0xcbf29ce484222325ULL;
    for (size_t i = 0; i < n; i++) {
        h = (h ^ p[i]) * 0x00000100000001b3ULL;
    }
    return h;
}

/* The NV12 test pattern of export_session.rs: Y rows padded by 16 bytes, UV rows by 8. */
static void nv12_pattern(uint32_t w, uint32_t h, uint8_t **y, size_t *y_len, size_t *y_stride,
                         uint8_t **uv, size_t *uv_len, size_t *uv_stride) {
    size_t cw = (w + 1) / 2, ch = (h + 1) / 2;
    *y_stride = w + 16;
    *uv_stride = 2 * cw + 8;
    *y_len = *y_stride * h;
    *uv_len = *uv_stride * ch;
    *y = calloc(*y_len, 1);
    *uv = calloc(*uv_len, 1);
    for (size_t r = 0; r < h; r++)
        for (size_t c = 0; c < w; c++) (*y)[r * *y_stride + c] = (uint8_t)((3 * c + 5 * r) & 255);
    for (size_t r = 0; r < ch; r++)
        for (size_t c = 0; c < cw; c++) {
            (*uv)[r * *uv_stride + 2 * c] = (uint8_t)((7 * c + 11 * r + 40) & 255);
            (*uv)[r * *uv_stride + 2 * c + 1] = (uint8_t)((13 * c + 3 * r + 90) & 255);
        }
}

static void check_errors(ArdetPipeline *p, const ArdetFrame *good) {
    ArdetResult results[4];
    size_t n = 0;
    /* A null handle, a bad enumeration value, a bad label: named errors, no crash. */
    CHECK(ardet_pipeline_run(NULL, good, NULL, 0, results, 4, &n) == ARDET_STATUS_NULL_ARGUMENT,
          "null pipeline");
    CHECK(strstr(ardet_last_error(), "pipeline") != NULL, "message '%s'", ardet_last_error());
    ArdetFrame bad = *good;
    bad.pose_kind = 9;
    CHECK(ardet_pipeline_run(p, &bad, NULL, 0, results, 4, &n) == ARDET_STATUS_INVALID_ARGUMENT,
          "bad pose kind");
    CHECK(strstr(ardet_last_error(), "pose_kind") != NULL, "message '%s'", ardet_last_error());
    bad = *good;
    bad.fx = -1.0f;
    CHECK(ardet_pipeline_upright(p, &bad, &(ArdetUpright){0}) == ARDET_STATUS_INVALID_ARGUMENT,
          "negative focal length");
    CHECK(strstr(ardet_last_error(), "intrinsics") != NULL, "message '%s'", ardet_last_error());
    bad = *good;
    bad.pose[12] = NAN;
    CHECK(ardet_pipeline_upright(p, &bad, &(ArdetUpright){0}) == ARDET_STATUS_INVALID_ARGUMENT,
          "NaN pose");
    ArdetDetection d = {10, 10, 50, 50, 999, 0.5f};
    CHECK(ardet_pipeline_run(p, good, &d, 1, results, 4, &n) == ARDET_STATUS_INVALID_ARGUMENT,
          "bad label");
    CHECK(strstr(ardet_last_error(), "dets[0].label") != NULL, "message '%s'", ardet_last_error());
    ArdetConfig config;
    ardet_config_default(&config);
    config.abi_version = 99;
    ArdetPipeline *q = (ArdetPipeline *)1;
    CHECK(ardet_pipeline_new(&config, &q) == ARDET_STATUS_INVALID_ARGUMENT && q == NULL,
          "wrong ABI version");
    ardet_config_default(&config);
    config.scale_db_toml = "[chair\nnot toml";
    CHECK(ardet_pipeline_new(&config, &q) == ARDET_STATUS_INVALID_ARGUMENT && q == NULL,
          "malformed scale database");
    CHECK(strstr(ardet_last_error(), "scale_db_toml") != NULL, "message '%s'", ardet_last_error());
    ardet_pipeline_free(NULL);
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s EXPORT.txt SCRATCH_DIR\n", argv[0]);
        return 2;
    }
    in = fopen(argv[1], "r");
    if (!in) {
        perror(argv[1]);
        return 2;
    }
    char map_path[4096];
    snprintf(map_path, sizeof map_path, "%s/map.bin", argv[2]);
    CHECK(ardet_abi_version() == ARDET_ABI_VERSION, "ABI version");

    ArdetConfig config;
    CHECK(ardet_config_default(&config) == ARDET_STATUS_OK, "config");
    ArdetPipeline *p = NULL;
    if (ardet_pipeline_new(&config, &p) != ARDET_STATUS_OK) {
        fprintf(stderr, "FAIL: ardet_pipeline_new: %s\n", ardet_last_error());
        return 1;
    }

    expect("ardet-ffi-export");
    CHECK(u64() == 1, "export version");
    expect("frames");
    uint64_t n_frames = u64();
    size_t compared = 0;
    for (uint64_t f = 0; f < n_frames; f++) {
        ArdetFrame frame;
        memset(&frame, 0, sizeof frame);
        expect("frame");
        frame.index = u64();
        frame.timestamp_s = f64();
        expect("pose");
        for (int i = 0; i < 16; i++) frame.pose[i] = f32();
        frame.pose_kind = ARDET_POSE_KIND_ARCORE_POSE;
        expect("intrinsics");
        frame.fx = f32();
        frame.fy = f32();
        frame.cx = f32();
        frame.cy = f32();
        frame.width = (uint32_t)u64();
        frame.height = (uint32_t)u64();
        expect("gravity");
        for (int i = 0; i < 3; i++) frame.gravity[i] = f32();
        frame.gravity_frame = (uint32_t)u64();
        expect("points");
        size_t n_points = (size_t)u64();
        /* x y z confidence, as ARCore's PointCloud.getPoints() delivers them. */
        float *points = malloc(4 * (n_points ? n_points : 1) * sizeof(float));
        for (size_t i = 0; i < n_points; i++) {
            for (int c = 0; c < 3; c++) points[4 * i + c] = f32();
            points[4 * i + 3] = 0.9f;
        }
        frame.points = points;
        frame.n_points = n_points;
        frame.point_stride = 4;
        expect("dets");
        size_t n_dets = (size_t)u64();
        ArdetDetection *dets = malloc((n_dets ? n_dets : 1) * sizeof *dets);
        for (size_t i = 0; i < n_dets; i++) {
            dets[i].x0 = f32();
            dets[i].y0 = f32();
            dets[i].x1 = f32();
            dets[i].y1 = f32();
            dets[i].label = (uint32_t)u64();
            dets[i].score = f32();
        }
        expect("upright");
        ArdetUpright want;
        want.roll_rad = f64();
        want.width = (uint32_t)u64();
        want.height = (uint32_t)u64();
        for (int i = 0; i < 9; i++) want.upright_from_original[i] = f64();

        if (f == 0) check_errors(p, &frame);

        ArdetUpright got;
        CHECK(ardet_pipeline_upright(p, &frame, &got) == ARDET_STATUS_OK, "upright: %s",
              ardet_last_error());
        CHECK(close_to(got.roll_rad, want.roll_rad), "frame %" PRIu64 " roll %.17g, Rust %.17g",
              f, got.roll_rad, want.roll_rad);
        CHECK(got.width == want.width && got.height == want.height, "frame %" PRIu64 " size", f);
        for (int i = 0; i < 9; i++)
            CHECK(close_to(got.upright_from_original[i], want.upright_from_original[i]),
                  "frame %" PRIu64 " upright_from_original[%d]", f, i);

        /* Results: first into a buffer too small, then fetched again. */
        size_t n_results = 0;
        ArdetResult *results = malloc((n_dets + 1) * sizeof *results);
        ArdetStatus s = ardet_pipeline_run(p, &frame, dets, n_dets, results, 0, &n_results);
        if (n_dets > 0) {
            CHECK(s == ARDET_STATUS_BUFFER_TOO_SMALL, "capacity 0 gives BUFFER_TOO_SMALL (%d)", s);
            s = ardet_pipeline_results(p, results, n_dets + 1, &n_results);
        }
        CHECK(s == ARDET_STATUS_OK, "run: %s", ardet_last_error());
        expect("results");
        size_t n_want = (size_t)u64();
        CHECK(n_results == n_want, "frame %" PRIu64 ": %zu results, Rust %zu", f, n_results, n_want);
        for (size_t i = 0; i < n_want; i++) {
            double box[4], factors[4], geometry[6];
            for (int k = 0; k < 4; k++) box[k] = f64();
            uint32_t label = (uint32_t)u64(), has_geometry = (uint32_t)u64();
            for (int k = 0; k < 4; k++) factors[k] = f64();
            for (int k = 0; k < 6; k++) geometry[k] = f64();
            uint64_t n_in = u64();
            if (i >= n_results) continue;
            const ArdetResult *r = &results[i];
            double got_box[4] = {r->x0, r->y0, r->x1, r->y1};
            double got_factors[4] = {r->p, r->p_l, r->p_scale, r->p_map};
            double got_geometry[6] = {r->loc[0], r->loc[1], r->loc[2], r->distance_m,
                                      r->size_m[0], r->size_m[1]};
            for (int k = 0; k < 4; k++) {
                CHECK(close_to(got_box[k], box[k]), "frame %" PRIu64 " result %zu box[%d]", f, i, k);
                CHECK(close_to(got_factors[k], factors[k]),
                      "frame %" PRIu64 " result %zu factor %d: %.17g, Rust %.17g", f, i, k,
                      got_factors[k], factors[k]);
            }
            CHECK(r->label == label && r->has_geometry == has_geometry && r->n_points == n_in,
                  "frame %" PRIu64 " result %zu label/geometry", f, i);
            for (int k = 0; has_geometry && k < 6; k++)
                CHECK(close_to(got_geometry[k], geometry[k]), "frame %" PRIu64 " result %zu geometry[%d]",
                      f, i, k);
            compared++;
        }

        if (f == 0) {
            /* An NV12 frame warped upright inside the library, against the Rust warp's hash. */
            expect("nv12");
            uint64_t want_hash = hex64();
            uint8_t *y, *uv;
            size_t y_len, y_stride, uv_len, uv_stride;
            nv12_pattern(frame.width, frame.height, &y, &y_len, &y_stride, &uv, &uv_len, &uv_stride);
            ArdetImage image;
            memset(&image, 0, sizeof image);
            image.format = ARDET_PIXEL_FORMAT_NV12;
            image.width = frame.width;
            image.height = frame.height;
            image.yuv_color = ARDET_YUV_COLOR_BT601_VIDEO;
            image.planes[0] = (ArdetPlane){y, y_len, y_stride, 1};
            image.planes[1] = (ArdetPlane){uv, uv_len, uv_stride, 2};
            frame.image = &image;
            ArdetUpright size;
            CHECK(ardet_pipeline_upright_image(p, &frame, NULL, 0, &size) ==
                      ARDET_STATUS_BUFFER_TOO_SMALL,
                  "asking for the size");
            size_t len = 3 * (size_t)size.width * size.height;
            uint8_t *rgb = malloc(len);
            CHECK(ardet_pipeline_upright_image(p, &frame, rgb, len, &size) == ARDET_STATUS_OK,
                  "upright image: %s", ardet_last_error());
            CHECK(fnv1a(rgb, len) == want_hash, "NV12 upright image hash %016" PRIx64 ", Rust %016" PRIx64,
                  fnv1a(rgb, len), want_hash);
            /* A chroma plane one byte short of its last pair (rows are padded by 8) is refused,
             * naming the plane. */
            image.planes[1].len = uv_len - 9;
            CHECK(ardet_pipeline_upright_image(p, &frame, rgb, len, &size) ==
                      ARDET_STATUS_INVALID_ARGUMENT,
                  "short chroma plane");
            CHECK(strstr(ardet_last_error(), "plane uv") != NULL, "message '%s'", ardet_last_error());
            frame.image = NULL;
            free(rgb);
            free(y);
            free(uv);
        }
        if (f == n_frames / 2) {
            /* Save and load the map mid-session: the rest must still match the Rust run. */
            CHECK(ardet_pipeline_save_map(p, map_path) == ARDET_STATUS_OK, "save map: %s",
                  ardet_last_error());
            CHECK(ardet_pipeline_load_map(p, map_path) == ARDET_STATUS_OK, "load map: %s",
                  ardet_last_error());
            CHECK(ardet_pipeline_load_map(p, "/nonexistent/map.bin") == ARDET_STATUS_IO,
                  "missing map file");
            CHECK(strstr(ardet_last_error(), "/nonexistent/map.bin") != NULL, "message '%s'",
                  ardet_last_error());
        }
        free(points);
        free(dets);
        free(results);
    }
    expect("end");
    fclose(in);
    ardet_pipeline_free(p);
    printf("ffi_test: %" PRIu64 " frames, %zu results equal to the Rust pipeline's, %d failures\n",
           n_frames, compared, failures);
    return failures == 0 ? 0 : 1;
}
