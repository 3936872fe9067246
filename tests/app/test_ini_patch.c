/* tests/app/test_ini_patch.c - scenario overrides on a controller file (firmware/app/ini_patch.c),
 * checked through the controller's own loader. */
#include <stdlib.h>
#include <string.h>

#include "controller_config.h"
#include "ini_patch.h"
#include "test_support.h"

static void test_set_replace_add_append(void **state)
{
    (void)state;
    char text[512] = "[a]\nx = 1 ; comment\ny = 2\n[b]\nz = 3\n";
    assert_int_equal(ini_patch_set(text, sizeof text, "a", "x", "10"), 0);
    assert_string_equal(text, "[a]\nx = 10\ny = 2\n[b]\nz = 3\n");
    assert_int_equal(ini_patch_set(text, sizeof text, "b", "w", "4"), 0);
    assert_string_equal(text, "[a]\nx = 10\ny = 2\n[b]\nw = 4\nz = 3\n");
    assert_int_equal(ini_patch_set(text, sizeof text, "c", "k", "5"), 0);
    assert_string_equal(text, "[a]\nx = 10\ny = 2\n[b]\nw = 4\nz = 3\n[c]\nk = 5\n");
    /* a key of the same name in another section is not touched */
    assert_int_equal(ini_patch_set(text, sizeof text, "b", "x", "7"), 0);
    assert_non_null(strstr(text, "[a]\nx = 10\n"));
    char small[16] = "[a]\nx = 1\n";
    assert_int_equal(ini_patch_set(small, sizeof small, "a", "x", "123456789"), -1);
}

/* The real controller file, patched as lau_wai_line does, loads with the new gain. */
static void test_controller_file_patched(void **state)
{
    (void)state;
    size_t cap = 0;
    char *text = ini_patch_read_file("config/controllers/default.ini", 4096, &cap);
    assert_non_null(text);
    assert_int_equal(ini_patch_set(text, cap, "closed_loop", "gain_pos_1_s", "10"), 0);
    assert_int_equal(ini_patch_set(text, cap, "limits", "velocity_frac", "0.9"), 0);
    redundancy_params_t p;
    char err[256];
    if (controller_config_parse_string(text, "default.ini (patched)", &p, err, sizeof err) != 0) {
        fail_msg("%s", err);
    }
    assert_near(r_to_double(p.gain_pos_1_s), 10.0, 1e-9);
    assert_near(r_to_double(p.limit_velocity_frac), 0.9, 1e-9);
    /* a bad override is caught by the controller's loader, with the key */
    assert_int_equal(ini_patch_set(text, cap, "limits", "velocity_frac", "fast"), 0);
    assert_int_equal(controller_config_parse_string(text, "patched", &p, err, sizeof err), -1);
    assert_non_null(strstr(err, "velocity_frac"));
    free(text);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_set_replace_add_append),
        cmocka_unit_test(test_controller_file_patched),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
