# Compilers, flags and the scalar-type variants every library can be built in.

CC := gcc
AR := ar
CSTD := -std=c11 -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE
WARN := -Wall -Wextra -Werror -Wpedantic -Wshadow -Wvla -Wstrict-prototypes -Wmissing-prototypes
# firmware/core is held to more: no implicit float->double promotion.
CORE_WARN := -Wdouble-promotion -Wcast-qual -Wundef
OPT := -O2 -g

# Scalar-type variants. double is the host default; asan is double under
# AddressSanitizer + UBSan (any report fails the run).
VARIANTS := double float fixed asan
VARIANT_CFLAGS_double := -DREAL_DOUBLE
VARIANT_CFLAGS_float := -DREAL_FLOAT
VARIANT_CFLAGS_fixed := -DREAL_FIXED
VARIANT_CFLAGS_asan := -DREAL_DOUBLE -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
VARIANT_LDFLAGS_asan := -fsanitize=address,undefined
HOST_VARIANTS := double asan

INCLUDES := -Ifirmware/core -Ifirmware/config -Ifirmware/hal -Itests/support -I$(BUILD)/gen

DEPS_PKGS := build-essential pkg-config cppcheck libcmocka-dev libinih-dev python3 \
	liblcm-dev liblcm-bin liblcm-java openjdk-17-jdk-headless libode-dev libccd-dev \
	can-utils iproute2

LIBS :=
PROGS :=
TESTDIRS :=
TEST_LABELS :=
BENCH_TARGETS :=
GEN_STAMPS :=
LINT_DIRS := firmware sim tools tests
