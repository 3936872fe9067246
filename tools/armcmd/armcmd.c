/*
 * armcmd - send goals and operator commands to the controller over LCM.
 *
 *   armcmd [OPTIONS] enable|idle|home|estop|reset
 *   armcmd [OPTIONS] goal --to X,Y,Z [--from X,Y,Z] [--quat W,X,Y,Z] [--speed M_S]
 *          [--frame base|world|tool] [--loop open|closed] [--fixed-joint N]
 *          [--policy hierarchy|fixed|sine|regions|fcc_oa|sjvem|mjac|ieo]
 *          [--sine AMPLITUDE_RAD,PERIOD_S] [--id N]
 *   armcmd [OPTIONS] hold
 *   armcmd [OPTIONS] pelvis hold|auto|X,Y,Z [--speed M_S]
 * OPTIONS: --lcm-url=URL (default $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0),
 *          --dry-run (check and print, do not send), --joints N (arm size for the check, default 7)
 *
 * Positions in metres, angles in radians, speeds in m/s. --from makes the goal
 * a line (KIND_LINE) from that point; without it the line starts at the
 * current tool pose (KIND_POSE). The message is checked exactly as the
 * controller will check it (aw_check + lcm_link_check_*) before it is sent.
 */
#include <lcm/lcm.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "lcm_link.h"

#define BUF_MAX 4096

static int64_t wall_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static int usage(void)
{
    fprintf(stderr,
            "usage: armcmd [--lcm-url=URL] [--dry-run] [--joints N] enable|idle|home|estop|reset\n"
            "       armcmd [...] goal --to X,Y,Z [--from X,Y,Z] [--quat W,X,Y,Z] [--speed M_S]\n"
            "              [--frame base|world|tool] [--loop open|closed] [--fixed-joint N]\n"
            "              [--policy hierarchy|fixed|sine|regions|fcc_oa|sjvem|mjac|ieo]\n"
            "              [--sine AMPLITUDE_RAD,PERIOD_S] [--id N]\n"
            "       armcmd [...] hold\n"
            "       armcmd [...] pelvis hold|auto|X,Y,Z [--speed M_S]\n");
    return 2;
}

static int parse_vec(const char *s, double *out, int n)
{
    int i;
    char *end;
    for (i = 0; i < n; i++) {
        out[i] = strtod(s, &end);
        if (end == s || !isfinite(out[i])) {
            return -1;
        }
        s = end;
        if (i < n - 1) {
            if (*s != ',') {
                return -1;
            }
            s++;
        }
    }
    return *s == '\0' ? 0 : -1;
}

static int lookup(const char *s, const char *const *names, int n)
{
    int i;
    for (i = 0; i < n; i++) {
        if (strcmp(s, names[i]) == 0) {
            return i;
        }
    }
    return -1;
}

int main(int argc, char **argv)
{
    static const char *const cmds[] = {"", "enable", "idle", "home", "estop", "reset"};
    static const char *const frames[] = {"base", "world", "tool"};
    static const char *const loops[] = {"open", "closed"};
    static const char *const policies[] = {"hierarchy", "fixed", "sine", "regions", "fcc_oa", "sjvem", "mjac", "ieo"};
    lcm_link_config_t cfg;
    unsigned char buf[BUF_MAX];
    const char *verb = NULL;
    int dry = 0, i, n = -1;
    lcm_link_channel_t ch = LCM_CH_COUNT;
    char host[64] = "armcmd";
    aw_reason_t r;
    aw_error_t err;

    lcm_link_config_default(&cfg);
    for (i = 1; i < argc && argv[i][0] == '-'; i++) {
        if (strncmp(argv[i], "--lcm-url=", 10) == 0) {
            snprintf(cfg.url, sizeof cfg.url, "%s", argv[i] + 10);
        } else if (strcmp(argv[i], "--dry-run") == 0) {
            dry = 1;
        } else if (strcmp(argv[i], "--joints") == 0 && i + 1 < argc) {
            cfg.n_joints = atoi(argv[++i]);
        } else {
            return usage();
        }
    }
    if (i >= argc) {
        return usage();
    }
    verb = argv[i++];
    {
        char h[40];
        if (gethostname(h, sizeof h) == 0) {
            h[sizeof h - 1] = '\0';
            snprintf(host, sizeof host, "armcmd@%.20s", h);
        }
    }

    if (lookup(verb, cmds, 6) > 0) {
        armlcm_operator_command_t c = {.utime = wall_us(), .seq = (int32_t)(wall_us() % 1000000000), .command = (int8_t)lookup(verb, cmds, 6),
                                       .source = host};
        if (i != argc) {
            return usage();
        }
        ch = LCM_CH_OPERATOR_CMD;
        n = armlcm_operator_command_t_encode(buf, 0, BUF_MAX, &c);
    } else if (strcmp(verb, "goal") == 0 || strcmp(verb, "hold") == 0) {
        armlcm_cartesian_goal_t g;
        int have_to = 0;
        memset(&g, 0, sizeof g);
        g.utime = wall_us();
        g.goal_id = (int32_t)(wall_us() / 1000 % 2000000000);
        g.kind = strcmp(verb, "hold") == 0 ? ARMLCM_CARTESIAN_GOAL_T_KIND_HOLD : ARMLCM_CARTESIAN_GOAL_T_KIND_POSE;
        g.target.quat_wxyz[0] = 1;
        g.start.quat_wxyz[0] = 1;
        g.speed_m_s = 0.05;
        g.loop = ARMLCM_CARTESIAN_GOAL_T_LOOP_CLOSED;
        g.fixed_joint = ARMLCM_CARTESIAN_GOAL_T_FIXED_JOINT_AUTO;
        g.policy = ARMLCM_CARTESIAN_GOAL_T_POLICY_HIERARCHY;
        for (; i < argc; i++) {
            const char *o = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
            int k;
            if (!v) {
                return usage();
            }
            i++;
            if (strcmp(o, "--to") == 0 && parse_vec(v, g.target.position_m, 3) == 0) {
                have_to = 1;
            } else if (strcmp(o, "--from") == 0 && parse_vec(v, g.start.position_m, 3) == 0) {
                g.kind = ARMLCM_CARTESIAN_GOAL_T_KIND_LINE;
            } else if (strcmp(o, "--quat") == 0 && parse_vec(v, g.target.quat_wxyz, 4) == 0) {
                memcpy(g.start.quat_wxyz, g.target.quat_wxyz, sizeof g.start.quat_wxyz);
            } else if (strcmp(o, "--speed") == 0 && parse_vec(v, &g.speed_m_s, 1) == 0) {
            } else if (strcmp(o, "--frame") == 0 && (k = lookup(v, frames, 3)) >= 0) {
                g.frame = (int8_t)k;
            } else if (strcmp(o, "--loop") == 0 && (k = lookup(v, loops, 2)) >= 0) {
                g.loop = (int8_t)k;
            } else if (strcmp(o, "--policy") == 0 && (k = lookup(v, policies, 8)) >= 0) {
                g.policy = (int8_t)k;
            } else if (strcmp(o, "--fixed-joint") == 0) {
                double fj;
                if (parse_vec(v, &fj, 1) != 0 || fj != floor(fj) || fj < -1 || fj > 15) {
                    fprintf(stderr, "armcmd: --fixed-joint: a joint index 0..%d or -1\n", cfg.n_joints - 1);
                    return 2;
                }
                g.fixed_joint = (int8_t)fj;
            } else if (strcmp(o, "--sine") == 0) {
                double as[2];
                if (parse_vec(v, as, 2) != 0) {
                    return usage();
                }
                g.sine_amplitude_rad = as[0];
                g.sine_period_s = as[1];
            } else if (strcmp(o, "--id") == 0) {
                double id;
                if (parse_vec(v, &id, 1) != 0 || id < 0 || id > 2147483647.0 || id != floor(id)) {
                    return usage();
                }
                g.goal_id = (int32_t)id;
            } else {
                fprintf(stderr, "armcmd: bad option or value: %s %s\n", o, v);
                return 2;
            }
        }
        if (!have_to && g.kind != ARMLCM_CARTESIAN_GOAL_T_KIND_HOLD) {
            fprintf(stderr, "armcmd: goal needs --to X,Y,Z\n");
            return 2;
        }
        r = lcm_link_check_goal(&cfg, &g);
        if (r != AW_OK) {
            fprintf(stderr, "armcmd: the controller would reject this goal (%s): check the quaternion is unit, "
                            "0 < speed <= %.3g m/s, the fixed joint < %d, and --sine with a period > 0\n",
                    aw_reason_name(r), cfg.max_goal_speed_m_s, cfg.n_joints);
            return 1;
        }
        ch = LCM_CH_GOAL;
        n = armlcm_cartesian_goal_t_encode(buf, 0, BUF_MAX, &g);
    } else if (strcmp(verb, "pelvis") == 0) {
        armlcm_pelvis_command_t p;
        memset(&p, 0, sizeof p);
        p.utime = wall_us();
        p.command_id = (int32_t)(wall_us() / 1000 % 2000000000);
        p.target.quat_wxyz[0] = 1;
        p.max_speed_m_s = 0.05;
        p.max_angular_speed_rad_s = 0.2;
        if (i >= argc) {
            return usage();
        }
        if (strcmp(argv[i], "hold") == 0) {
            p.mode = ARMLCM_PELVIS_COMMAND_T_MODE_HOLD;
        } else if (strcmp(argv[i], "auto") == 0) {
            p.mode = ARMLCM_PELVIS_COMMAND_T_MODE_AUTO;
        } else if (parse_vec(argv[i], p.target.position_m, 3) == 0) {
            p.mode = ARMLCM_PELVIS_COMMAND_T_MODE_TARGET;
        } else {
            return usage();
        }
        i++;
        if (i + 1 < argc && strcmp(argv[i], "--speed") == 0) {
            if (parse_vec(argv[i + 1], &p.max_speed_m_s, 1) != 0) {
                return usage();
            }
            i += 2;
        }
        if (i != argc) {
            return usage();
        }
        r = lcm_link_check_pelvis(&cfg, &p);
        if (r != AW_OK) {
            fprintf(stderr, "armcmd: the controller would reject this pelvis command (%s): 0 < speed <= %.3g m/s\n",
                    aw_reason_name(r), cfg.max_pelvis_speed_m_s);
            return 1;
        }
        ch = LCM_CH_PELVIS_CMD;
        n = armlcm_pelvis_command_t_encode(buf, 0, BUF_MAX, &p);
    } else {
        return usage();
    }
    if (n <= 0) {
        fprintf(stderr, "armcmd: encoding failed\n");
        return 1;
    }
    r = aw_check(lcm_link_channel_type(ch), buf, n, &err);
    if (r != AW_OK) {
        fprintf(stderr, "armcmd: the controller would reject this message: %s at %s\n", aw_reason_name(r), err.field);
        return 1;
    }
    if (dry) {
        printf("%s ", lcm_link_channel_name(ch));
        aw_csv_header(stdout, lcm_link_channel_type(ch));
        printf("\n%s ", lcm_link_channel_name(ch));
        aw_csv_row(stdout, lcm_link_channel_type(ch), buf, n);
        printf("\n");
        return 0;
    }
    {
        lcm_t *lcm = lcm_create(cfg.url);
        if (!lcm) {
            fprintf(stderr, "armcmd: cannot create LCM for %s (is there a multicast route? docs/lcm.md)\n", cfg.url);
            return 1;
        }
        if (lcm_publish(lcm, lcm_link_channel_name(ch), buf, (unsigned)n) != 0) {
            fprintf(stderr, "armcmd: publish on %s failed\n", lcm_link_channel_name(ch));
            lcm_destroy(lcm);
            return 1;
        }
        lcm_destroy(lcm);
    }
    printf("armcmd: sent %s on %s (%d bytes)\n", verb, lcm_link_channel_name(ch), n);
    return 0;
}
