/* The test build of the strategy table (tests/core/test_strategy_plugin.c): the firmware's table with one
 * line more, the test-only strategy of strategy_probe.c. */
#define STRATEGY_EXTRA(X) X(probe)
#include "strategy/strategy_table.c"
