# The config loaders' tests (issue 15): every loader of firmware/config
# (robot, controller, scenario, bus, body) and the INI reader they share
# (cfg_parse.c), in one place. The loaders are in libarmcfg (mk/core.mk).
TESTDIRS += config
TESTDIR_VARIANTS_config := double float fixed asan
TESTDIR_LIBS_config := armcfg armcore
TESTDIR_EXTRA_SRCS_config := tests/support/test_support.c
