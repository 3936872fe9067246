# firmware/core: the pure C11 kinematics and control core, in every scalar
# variant; firmware/config: the INI loaders that fill its structs (host only).

LIBS += armcore armcfg
LIB_SRCS_armcore := $(sort $(wildcard firmware/core/*.c firmware/core/*/*.c))
LIB_VARIANTS_armcore := double float fixed asan
LIB_SRCS_armcfg := $(sort $(wildcard firmware/config/*.c))
LIB_VARIANTS_armcfg := double float fixed asan

# tests/core/test_*.c: every core suite runs in all four variants.
TESTDIRS += core
TESTDIR_VARIANTS_core := double float fixed asan
TESTDIR_LIBS_core := armcfg armcore
TESTDIR_LDLIBS_core := -linih
TESTDIR_EXTRA_SRCS_core := tests/support/test_support.c
# The strategy plug-in test: the table with the test-only strategy probe (docs/redundancy.md, "Adding a strategy").
TEST_EXTRA_SRCS_core_test_strategy_plugin := tests/core/strategy_table_probe.c tests/core/strategy_probe.c
