/*
 * lcmlog2csv - turns an LCM log (lcm-logger) into one CSV per channel.
 *
 * usage: lcmlog2csv [-c CHANNEL]... LOGFILE OUTDIR
 *
 * Each event's type is found by its own fingerprint among the armlcm types,
 * the payload is checked with aw_check (the same bounded walk the controller
 * uses, so a corrupt log cannot crash the reader) and written as a row of
 * OUTDIR/<CHANNEL>.csv: "log_utime" (the logger's receive time, us) followed
 * by every field, flattened ("a.b_3"), arrays padded to their maxima, doubles
 * with 17 significant digits (exact).
 *
 * A channel's CSV holds one type: the type most of the channel's valid
 * events have (a first pass counts them), so one message of another type
 * published on a channel is rejected and reported, not the channel's real
 * messages. Events of unknown types, of another type than their channel's,
 * or failing the check are counted and reported (event number and byte
 * offset), not written.
 *
 * The log itself is read by lcmlog_read.c: garbage between events is
 * skipped to the next sync word, a bad event header likewise, and a log cut
 * mid-event is reported; each is printed with its byte offsets and the last
 * good event before it.
 *
 * Prints one summary line per channel ("rows N  unknown type N  rejected N"),
 * then "log damaged: ..." when the log was. Exit 0 when every event of the
 * log could be read (messages refused by type or check do not change it:
 * they are in the summary), 1 when part of the log could not be read
 * (garbage, bad headers, a cut event, an I/O error) or a CSV could not be
 * written, 2 on a usage error.
 */
#include <stdio.h>
#include <string.h>

#include "lcmlog_read.h"

#define MAX_FILTERS 32

static int usage(void)
{
    fprintf(stderr, "usage: lcmlog2csv [-c CHANNEL]... LOGFILE OUTDIR\n"
                    "  -c CHANNEL  convert only this channel (repeatable, at most 32)\n");
    return 2;
}

int main(int argc, char **argv)
{
    const char *filters[MAX_FILTERS];
    int i, n_filters = 0;
    const char *log_path = NULL, *out_dir = NULL;

    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
            usage();
            return 0;
        }
        if (strcmp(argv[i], "-c") == 0) {
            if (i + 1 >= argc || n_filters >= MAX_FILTERS) {
                fprintf(stderr, "lcmlog2csv: -c needs a channel (at most %d)\n", MAX_FILTERS);
                return usage();
            }
            filters[n_filters++] = argv[++i];
        } else if (argv[i][0] == '-') {
            fprintf(stderr, "lcmlog2csv: unknown option %s\n", argv[i]);
            return usage();
        } else if (!log_path) {
            log_path = argv[i];
        } else if (!out_dir) {
            out_dir = argv[i];
        } else {
            return usage();
        }
    }
    if (!log_path || !out_dir) {
        return usage();
    }
    return lcmlog_to_csv(log_path, out_dir, filters, n_filters, stdout, stderr);
}
