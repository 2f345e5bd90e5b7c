/* The GPU code on a real GLFW window's context, under Xvfb: the third context
 * backend, the one the editor uses. */
#include <GLFW/glfw3.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include <cmocka.h>

#include "glfw_context.h"
#include "gpu/gpu.h"
#include "result.h"
#include "scenes.h"

static void test_pyramid_and_trace_on_a_window(void **state)
{
    (void)state;
    assert_true(glfwInit());
    GLFWwindow *win = NULL;
    if (st_glfw_window_create(64, 64, "strata test", 0, &win))
        fail_msg("%s", st_error_detail());
    st_gl_context ctx;
    st_glfw_context_wrap(win, &ctx);
    st_gpu *g = NULL;
    assert_int_equal(st_gpu_create(&ctx, &g), ST_OK);
    print_message("GLFW context: %s, %s\n", st_gpu_get_info(g)->renderer, st_gpu_get_info(g)->version);
    st_map *m = NULL;
    assert_int_equal(st_scene_create("seams", 77, 45, &m), ST_OK);
    for (int r = 0; r < 2; r++) {
        st_gpu_pyramid *p = NULL;
        assert_int_equal(st_gpu_pyramid_create(g, m, &(st_gpu_pyramid_desc){.reduce = (st_reduce)r}, &p),
                         ST_OK);
        if (st_gpu_pyramid_check(p, m))
            fail_msg("%s", st_error_detail());
        st_pyramid *cp = NULL;
        assert_int_equal(st_pyramid_create_for(m, ST_SURFACE_SMOOTH, (st_reduce)r, &cp), ST_OK);
        st_trace_opts o = {.method = r == ST_REDUCE_GAP ? ST_METHOD_MAXMIN : ST_METHOD_MAXMIN_PAPER};
        const float dir[3] = {0.6f, -0.8f, -0.03f};
        float hits[32 * 24 * 4];
        st_hit cpu[32 * 24];
        assert_int_equal(st_gpu_trace_grid(g, p, &o, dir, 1.0f, 32, 24, hits, NULL, NULL), ST_OK);
        st_trace_grid(m, cp, &o, dir, 1.0f, 32, 24, NULL, cpu, NULL);
        int same = 0;
        for (int i = 0; i < 32 * 24; i++) {
            st_hit h = {.hit = hits[4 * i + 2] >= 0.0f, .x = hits[4 * i], .y = hits[4 * i + 1],
                        .h = hits[4 * i + 2], .iters = (int)hits[4 * i + 3]};
            same += st_hit_agree(&h, &cpu[i]) && h.iters == cpu[i].iters;
        }
        assert_true(same * 1000 >= 32 * 24 * 999);
        st_pyramid_destroy(&cp);
        st_gpu_pyramid_destroy(&p);
    }
    st_map_destroy(&m);
    st_gpu_destroy(&g);
    st_gl_context_destroy(&ctx);
    glfwDestroyWindow(win);
    glfwTerminate();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pyramid_and_trace_on_a_window),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
