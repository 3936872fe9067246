/* libFuzzer target: the robot config loader and the number parsers on
 * arbitrary bytes. Any crash, sanitizer report or accepted model that fails
 * validation is a bug. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "cfg_parse.h"
#include "chain_model.h"
#include "robot_config.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 1 << 16) {
        return 0;
    }
    char *text = malloc(size + 1);
    if (!text) {
        return 0;
    }
    memcpy(text, data, size);
    text[size] = '\0';
    chain_model_t m;
    char err[256];
    if (robot_config_parse_string(text, "fuzz.ini", &m, err, sizeof err) == 0) {
        /* whatever the loader accepts must be a valid model */
        if (chain_validate(&m, NULL) != CHAIN_OK) {
            abort();
        }
    } else if (err[0] == '\0') {
        abort(); /* a refusal must say why */
    }
    double v[8];
    (void)cfg_parse_double(text, v);
    (void)cfg_parse_list(text, v, 8);
    long l;
    (void)cfg_parse_int(text, &l);
    free(text);
    return 0;
}
