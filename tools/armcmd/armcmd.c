/*
 * armcmd - send goals and operator commands to the controller over LCM.
 *
 *   armcmd [OPTIONS] enable|idle|home|estop|reset
 *   armcmd [OPTIONS] goal --to X,Y,Z [--from X,Y,Z] [--quat W,X,Y,Z] [--speed M_S] [--angular-speed RAD_S]
 *          [--frame base|world|tool] [--loop open|closed] [--fixed-joint N]
 *          [--policy NAME]   (hierarchy, regions, or a strategy's policy: strategy_policy_find)
 *          [--sine AMPLITUDE_RAD,PERIOD_S] [--id N]
 *   armcmd [OPTIONS] hold
 *   armcmd [OPTIONS] pelvis hold|auto|X,Y,Z [--speed M_S]
 * OPTIONS: --lcm-url=URL (default $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0),
 *          --dry-run (check and print, do not send), --joints N (arm size for the check, default 7)
 * (armcmd --help: one line per option.) Options may come anywhere, as
 * "--opt VALUE" or "--opt=VALUE", each at most once; numbers are decimal
 * only (no hex, inf, nan, overflow or denormals) and integers are checked
 * whole (--joints x is refused, not read as 0). A bad or repeated option is
 * refused (exit 2) with its line of --help, an unknown one with the list.
 *
 * Positions in metres, angles in radians, speeds in m/s. --from makes the goal
 * a line (KIND_LINE) from that point; without it the line starts at the
 * current tool pose (KIND_POSE). The message is checked as the controller
 * will check it before it is sent: aw_check (the wire), lcm_link_check_* (a
 * scene's, a pelvis command's meaning) and, for a goal, the controller
 * intake's state-free checks (goal_check_request) with default.ini's [goal]
 * limits (a controller run with other limits may still refuse it).
 */
#include <errno.h>
#include <lcm/lcm.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cfg_parse.h"
#include "collision_config.h"
#include "goal_config.h"
#include "lcm_link.h"
#include "scene_obstacles.h"
#include "strategy/strategy.h"

#define BUF_MAX 4096

static int64_t wall_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* Where an option applies. */
enum { V_ANY = 1, V_GOAL = 2, V_PELVIS = 4, V_SCENE = 8 };

typedef enum {
    O_LCM_URL,
    O_DRY_RUN,
    O_JOINTS,
    O_HELP,
    O_TO,
    O_FROM,
    O_QUAT,
    O_SPEED,
    O_ANGULAR_SPEED,
    O_FRAME,
    O_LOOP,
    O_FIXED_JOINT,
    O_POLICY,
    O_SINE,
    O_ID,
    N_OPTS
} opt_id_t;

/* The options, one line each: --help prints them all, a bad value prints its option's line. */
typedef struct {
    const char *name;
    const char *arg; /* NULL: a flag without a value */
    unsigned verbs;
    const char *help;
} opt_t;

static const opt_t opts[N_OPTS] = {
    [O_LCM_URL] = {"--lcm-url", "URL", V_ANY,
                   "LCM URL to publish on (default $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0)"},
    [O_DRY_RUN] = {"--dry-run", NULL, V_ANY, "check the message and print it as CSV, do not send it"},
    [O_JOINTS] = {"--joints", "N", V_ANY, "joints of the arm, for the fixed-joint check (integer 1..16, default 7)"},
    [O_HELP] = {"--help", NULL, V_ANY, "print this help and exit"},
    [O_TO] = {"--to", "X,Y,Z", V_GOAL, "goal: target tool position (m, in --frame); required"},
    [O_FROM] = {"--from", "X,Y,Z", V_GOAL, "goal: line start (m); without it the line starts at the tool's pose"},
    [O_QUAT] = {"--quat", "W,X,Y,Z", V_GOAL, "goal: target tool orientation, a unit quaternion (default 1,0,0,0)"},
    [O_SPEED] = {"--speed", "M_S", V_GOAL | V_PELVIS, "goal, pelvis: speed along the line (m/s, > 0; default 0.05)"},
    [O_ANGULAR_SPEED] = {"--angular-speed", "RAD_S", V_GOAL,
                         "goal: orientation rate (rad/s, >= 0; 0 = the controller's default, the default)"},
    [O_FRAME] = {"--frame", "base|world|tool", V_GOAL, "goal: frame the positions are in (default base)"},
    [O_LOOP] = {"--loop", "open|closed", V_GOAL, "goal: open- or closed-loop tracking (default closed)"},
    [O_FIXED_JOINT] = {"--fixed-joint", "N", V_GOAL,
                       "goal: index of the joint held fixed, 0..joints-1 (-1 = the controller's, default)"},
    [O_POLICY] = {"--policy", "NAME", V_GOAL,
                  "goal: hierarchy, regions or a strategy's policy (fixed, sine, ...: the strategy table; default "
                  "hierarchy)"},
    [O_SINE] = {"--sine", "AMP_RAD,PERIOD_S", V_GOAL, "goal, policy sine: amplitude (rad) and period (s, > 0)"},
    [O_ID] = {"--id", "N", V_GOAL | V_SCENE, "goal, scene: id, integer 0..2147483647 (default from the clock)"},
};

static void opt_line(FILE *f, const opt_t *o)
{
    char head[48];
    snprintf(head, sizeof head, "%s%s%s", o->name, o->arg ? " " : "", o->arg ? o->arg : "");
    fprintf(f, "  %-30s %s\n", head, o->help);
}

static void usage_text(FILE *f)
{
    fprintf(f, "usage: armcmd [OPTIONS] enable|idle|home|estop|reset\n"
               "       armcmd [OPTIONS] goal --to X,Y,Z [GOAL OPTIONS]\n"
               "       armcmd [OPTIONS] hold\n"
               "       armcmd [OPTIONS] pelvis hold|auto|X,Y,Z [--speed M_S]\n"
               "       armcmd [OPTIONS] scene SCENE_FILE|clear [--id N]   (the scene file's static objects as ARM_SCENE)\n"
               "Sends one goal or operator command over LCM, checked first as the controller checks it.\n"
               "Numbers are decimal (no hex, inf or nan); each option at most once.\n"
               "options:\n");
    for (int i = 0; i < N_OPTS; i++) {
        opt_line(f, &opts[i]);
    }
}

static int usage(void)
{
    usage_text(stderr);
    return 2;
}

/* "armcmd: OPTION: message" and the option's line of --help; exit status 2. */
static int bad_opt(opt_id_t id, const char *fmt, const char *value)
{
    fprintf(stderr, "armcmd: %s: ", opts[id].name);
    fprintf(stderr, fmt, value);
    fputc('\n', stderr);
    opt_line(stderr, &opts[id]);
    return 2;
}

/* A decimal number only (cfg_parse_decimal). */
static int strict_number(const char *s, size_t len, double *out) { return cfg_parse_decimal(s, len, out); }

/* Exactly n comma-separated decimal numbers. Returns 0 or -1. */
static int parse_vec(const char *s, double *out, int n)
{
    for (int i = 0; i < n; i++) {
        const char *comma = strchr(s, ',');
        size_t len = comma ? (size_t)(comma - s) : strlen(s);
        if ((i < n - 1) != (comma != NULL) || strict_number(s, len, &out[i]) != 0) {
            return -1;
        }
        s = comma ? comma + 1 : s + len;
    }
    return 0;
}

/* A decimal integer lo..hi (no sign other than '-', no blanks, no hex). Returns 0 or -1. */
static int parse_int(const char *s, long lo, long hi, long *out)
{
    const char *p = s + (*s == '-');
    if (*p < '0' || *p > '9') {
        return -1;
    }
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (*end != '\0' || errno != 0 || v < lo || v > hi) {
        return -1;
    }
    *out = v;
    return 0;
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

/* The option named by arg ("--name" or "--name=value"; *value set for the latter), or N_OPTS. */
static opt_id_t find_opt(const char *arg, const char **value)
{
    *value = NULL;
    for (int i = 0; i < N_OPTS; i++) {
        size_t n = strlen(opts[i].name);
        if (strncmp(arg, opts[i].name, n) == 0 && (arg[n] == '\0' || arg[n] == '=')) {
            if (arg[n] == '=') {
                *value = arg + n + 1;
            }
            return (opt_id_t)i;
        }
    }
    return N_OPTS;
}

int main(int argc, char **argv)
{
    static const char *const cmds[] = {"", "enable", "idle", "home", "estop", "reset"};
    static const char *const frames[] = {"base", "world", "tool"};
    static const char *const loops[] = {"open", "closed"};
    lcm_link_config_t cfg;
    unsigned char buf[BUF_MAX];
    const char *verb = NULL;
    const char *val[N_OPTS] = {0};
    int given[N_OPTS] = {0};
    const char *pos[2];
    int npos = 0, dry = 0, i, n = -1;
    lcm_link_channel_t ch = LCM_CH_COUNT;
    char host[64] = "armcmd";
    aw_reason_t r;
    aw_error_t err;

    lcm_link_config_default(&cfg);
    /* every argument first: options (each at most once, anywhere), then the command and its target */
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strncmp(a, "--", 2) == 0) {
            const char *v;
            opt_id_t id = find_opt(a, &v);
            if (id == N_OPTS) {
                fprintf(stderr, "armcmd: %s: unknown option; the options are:\n", a);
                for (int k = 0; k < N_OPTS; k++) {
                    opt_line(stderr, &opts[k]);
                }
                return 2;
            }
            if (given[id]) {
                return bad_opt(id, "given twice%s", "");
            }
            given[id] = 1;
            if (opts[id].arg != NULL) {
                if (v == NULL) {
                    if (i + 1 >= argc) {
                        return bad_opt(id, "needs a value%s", "");
                    }
                    v = argv[++i];
                }
            } else if (v != NULL) {
                return bad_opt(id, "takes no value ('%s')", v);
            }
            val[id] = v;
        } else if (npos < 2) {
            pos[npos++] = a;
        } else {
            fprintf(stderr, "armcmd: unexpected argument '%s'\n", a);
            return usage();
        }
    }
    if (given[O_HELP]) {
        usage_text(stdout);
        return 0;
    }
    if (npos == 0) {
        fprintf(stderr, "armcmd: no command given\n");
        return usage();
    }
    verb = pos[0];
    int is_cmd = lookup(verb, cmds, 6) > 0;
    int is_goal = strcmp(verb, "goal") == 0 || strcmp(verb, "hold") == 0;
    int is_pelvis = strcmp(verb, "pelvis") == 0;
    int is_scene = strcmp(verb, "scene") == 0;
    if (!is_cmd && !is_goal && !is_pelvis && !is_scene) {
        fprintf(stderr, "armcmd: unknown command '%s'\n", verb);
        return usage();
    }
    unsigned mask = V_ANY | (is_goal ? V_GOAL : 0u) | (is_pelvis ? V_PELVIS : 0u) | (is_scene ? V_SCENE : 0u);
    for (int k = 0; k < N_OPTS; k++) {
        if (given[k] && !(opts[k].verbs & mask)) {
            return bad_opt((opt_id_t)k, "is not an option of '%s'", verb);
        }
    }
    if (npos != (is_pelvis || is_scene ? 2 : 1)) {
        if (is_pelvis) {
            fprintf(stderr, "armcmd: pelvis needs hold, auto or a target X,Y,Z\n");
        } else if (is_scene) {
            fprintf(stderr, "armcmd: scene needs a scene file or clear\n");
        } else {
            fprintf(stderr, "armcmd: unexpected argument '%s' after %s\n", pos[1], verb);
        }
        return usage();
    }
    if (given[O_LCM_URL]) {
        if (val[O_LCM_URL][0] == '\0' || strlen(val[O_LCM_URL]) >= sizeof cfg.url) {
            return bad_opt(O_LCM_URL, "'%s' is empty or too long", val[O_LCM_URL]);
        }
        snprintf(cfg.url, sizeof cfg.url, "%s", val[O_LCM_URL]);
    }
    dry = given[O_DRY_RUN];
    if (given[O_JOINTS]) {
        long nj;
        if (parse_int(val[O_JOINTS], 1, ARMLCM_JOINT_STATE_T_MAX_JOINTS, &nj) != 0) {
            return bad_opt(O_JOINTS, "'%s' is not an integer 1..16", val[O_JOINTS]);
        }
        cfg.n_joints = (int)nj;
    }
    {
        char h[40];
        if (gethostname(h, sizeof h) == 0) {
            h[sizeof h - 1] = '\0';
            snprintf(host, sizeof host, "armcmd@%.20s", h);
        }
    }

    if (is_cmd) {
        armlcm_operator_command_t c = {.utime = wall_us(),
                                       .seq = (int32_t)(wall_us() % 1000000000),
                                       .command = (int8_t)lookup(verb, cmds, 6),
                                       .source = host};
        ch = LCM_CH_OPERATOR_CMD;
        n = armlcm_operator_command_t_encode(buf, 0, BUF_MAX, &c);
    } else if (is_goal) {
        armlcm_cartesian_goal_t g;
        int k;
        memset(&g, 0, sizeof g);
        g.utime = wall_us();
        g.goal_id = (int32_t)(wall_us() / 1000 % 2000000000);
        g.kind = strcmp(verb, "hold") == 0 ? ARMLCM_CARTESIAN_GOAL_T_KIND_HOLD : ARMLCM_CARTESIAN_GOAL_T_KIND_POSE;
        g.target.quat_wxyz[0] = 1;
        g.speed_m_s = 0.05;
        g.loop = ARMLCM_CARTESIAN_GOAL_T_LOOP_CLOSED;
        g.fixed_joint = ARMLCM_CARTESIAN_GOAL_T_FIXED_JOINT_AUTO;
        g.policy = ARMLCM_CARTESIAN_GOAL_T_POLICY_HIERARCHY;
        if (given[O_TO] && parse_vec(val[O_TO], g.target.position_m, 3) != 0) {
            return bad_opt(O_TO, "'%s' is not 3 decimal numbers X,Y,Z", val[O_TO]);
        }
        if (given[O_FROM]) {
            if (parse_vec(val[O_FROM], g.start_m, 3) != 0) {
                return bad_opt(O_FROM, "'%s' is not 3 decimal numbers X,Y,Z", val[O_FROM]);
            }
            g.kind = ARMLCM_CARTESIAN_GOAL_T_KIND_LINE;
        }
        if (given[O_QUAT]) {
            if (parse_vec(val[O_QUAT], g.target.quat_wxyz, 4) != 0) {
                return bad_opt(O_QUAT, "'%s' is not 4 decimal numbers W,X,Y,Z", val[O_QUAT]);
            }
        }
        if (given[O_SPEED] && parse_vec(val[O_SPEED], &g.speed_m_s, 1) != 0) {
            return bad_opt(O_SPEED, "'%s' is not a decimal number (normal range: no overflow, no denormal)", val[O_SPEED]);
        }
        if (given[O_ANGULAR_SPEED] && parse_vec(val[O_ANGULAR_SPEED], &g.angular_speed_rad_s, 1) != 0) {
            return bad_opt(O_ANGULAR_SPEED, "'%s' is not a decimal number (normal range: no overflow, no denormal)",
                           val[O_ANGULAR_SPEED]);
        }
        if (given[O_FRAME]) {
            if ((k = lookup(val[O_FRAME], frames, 3)) < 0) {
                return bad_opt(O_FRAME, "'%s' is not base, world or tool", val[O_FRAME]);
            }
            g.frame = (int8_t)k;
        }
        if (given[O_LOOP]) {
            if ((k = lookup(val[O_LOOP], loops, 2)) < 0) {
                return bad_opt(O_LOOP, "'%s' is not open or closed", val[O_LOOP]);
            }
            g.loop = (int8_t)k;
        }
        if (given[O_POLICY]) {
            if ((k = strategy_policy_find(val[O_POLICY])) < 0) {
                char msg[200] = "'%s' is not a policy (";
                for (int id = 0, nn = 0; id < STRATEGY_POLICY_MAX; id++) {
                    const char *pn = strategy_policy_name(id); /* the names the strategy table gives */
                    size_t u = strlen(msg);
                    if (pn != NULL) {
                        snprintf(msg + u, sizeof msg - u, "%s%s", nn++ > 0 ? " " : "", pn);
                    }
                }
                strncat(msg, ")", sizeof msg - strlen(msg) - 1);
                return bad_opt(O_POLICY, msg, val[O_POLICY]);
            }
            g.policy = (int8_t)k;
        }
        if (given[O_FIXED_JOINT]) {
            long fj;
            if (parse_int(val[O_FIXED_JOINT], -1, ARMLCM_JOINT_STATE_T_MAX_JOINTS - 1, &fj) != 0) {
                return bad_opt(O_FIXED_JOINT, "'%s' is not a joint index (an integer, -1 = the controller's)",
                               val[O_FIXED_JOINT]);
            }
            g.fixed_joint = (int8_t)fj;
        }
        if (given[O_SINE]) {
            double as[2];
            if (parse_vec(val[O_SINE], as, 2) != 0) {
                return bad_opt(O_SINE, "'%s' is not 2 decimal numbers AMPLITUDE_RAD,PERIOD_S", val[O_SINE]);
            }
            g.sine_amplitude_rad = as[0];
            g.sine_period_s = as[1];
        }
        if (given[O_ID]) {
            long id;
            if (parse_int(val[O_ID], 0, 2147483647L, &id) != 0) {
                return bad_opt(O_ID, "'%s' is not an integer 0..2147483647", val[O_ID]);
            }
            g.goal_id = (int32_t)id;
        }
        if (!given[O_TO] && g.kind != ARMLCM_CARTESIAN_GOAL_T_KIND_HOLD) {
            fprintf(stderr, "armcmd: goal needs --to X,Y,Z\n");
            opt_line(stderr, &opts[O_TO]);
            return 2;
        }
        {
            /* the controller's own state-free checks (goal_config.h) with default.ini's [goal] limits */
            goal_limits_t lim;
            goal_limits_default(&lim);
            bool hold = g.kind == ARMLCM_CARTESIAN_GOAL_T_KIND_HOLD;
            goal_request_t rq = {hold, g.kind == ARMLCM_CARTESIAN_GOAL_T_KIND_LINE, g.start_m, g.target.position_m,
                                 g.target.quat_wxyz, g.speed_m_s, g.angular_speed_rad_s, g.fixed_joint + 1, cfg.n_joints,
                                 g.policy == ARMLCM_CARTESIAN_GOAL_T_POLICY_SINE, g.sine_amplitude_rad, g.sine_period_s};
            char why[160];
            if (goal_check_request(&lim, &rq, why, sizeof why) != 0) {
                fprintf(stderr, "armcmd: the controller would reject this goal: %s (the limits of "
                                "config/controllers/default.ini [goal])\n",
                        why);
                return 1;
            }
        }
        ch = LCM_CH_GOAL;
        n = armlcm_cartesian_goal_t_encode(buf, 0, BUF_MAX, &g);
    } else if (is_scene) {
        static armlcm_scene_t sc;
        static armlcm_obstacle_t ob[ARMLCM_SCENE_T_MAX_OBSTACLES];
        scene_obstacle_t so[ARMLCM_SCENE_T_MAX_OBSTACLES];
        int no = 0;
        if (strcmp(pos[1], "clear") != 0) {
            char e[300];
            no = scene_obstacles_load(pos[1], so, ARMLCM_SCENE_T_MAX_OBSTACLES, e, sizeof e);
            if (no < 0) {
                fprintf(stderr, "armcmd: %s\n", e);
                return 1;
            }
        }
        memset(&sc, 0, sizeof sc);
        sc.utime = wall_us();
        sc.scene_id = (int32_t)(wall_us() / 1000 % 2000000000);
        if (given[O_ID]) {
            long id;
            if (parse_int(val[O_ID], 0, 2147483647L, &id) != 0) {
                return bad_opt(O_ID, "'%s' is not an integer 0..2147483647", val[O_ID]);
            }
            sc.scene_id = (int32_t)id;
        }
        sc.n_obstacles = (int8_t)no;
        sc.obstacles = ob;
        for (int k = 0; k < no; k++) {
            memset(&ob[k], 0, sizeof ob[k]);
            ob[k].id = k + 1;
            ob[k].kind = ARMLCM_OBSTACLE_T_KIND_OBSTACLE;
            ob[k].shape = (int8_t)so[k].shape;
            memcpy(ob[k].pose.position_m, so[k].xyz_m, sizeof ob[k].pose.position_m);
            coll_rpy_to_quat(so[k].rpy_rad, ob[k].pose.quat_wxyz);
            memcpy(ob[k].size_m, so[k].size_m, sizeof ob[k].size_m);
        }
        r = lcm_link_check_scene(&sc);
        if (r != AW_OK) {
            fprintf(stderr, "armcmd: the controller would reject this scene (%s)\n", aw_reason_name(r));
            return 1;
        }
        ch = LCM_CH_SCENE;
        n = armlcm_scene_t_encode(buf, 0, BUF_MAX, &sc);
    } else {
        armlcm_pelvis_command_t p;
        const char *target = pos[1];
        memset(&p, 0, sizeof p);
        p.utime = wall_us();
        p.command_id = (int32_t)(wall_us() / 1000 % 2000000000);
        p.target.quat_wxyz[0] = 1;
        p.max_speed_m_s = 0.05;
        p.max_angular_speed_rad_s = 0.2;
        if (strcmp(target, "hold") == 0) {
            p.mode = ARMLCM_PELVIS_COMMAND_T_MODE_HOLD;
        } else if (strcmp(target, "auto") == 0) {
            p.mode = ARMLCM_PELVIS_COMMAND_T_MODE_AUTO;
        } else if (parse_vec(target, p.target.position_m, 3) == 0) {
            p.mode = ARMLCM_PELVIS_COMMAND_T_MODE_TARGET;
        } else {
            fprintf(stderr, "armcmd: pelvis: '%s' is not hold, auto or 3 decimal numbers X,Y,Z\n", target);
            return usage();
        }
        if (given[O_SPEED] && parse_vec(val[O_SPEED], &p.max_speed_m_s, 1) != 0) {
            return bad_opt(O_SPEED, "'%s' is not a decimal number (normal range: no overflow, no denormal)", val[O_SPEED]);
        }
        r = lcm_link_check_pelvis(&cfg, &p);
        if (r != AW_OK) {
            fprintf(stderr, "armcmd: the controller would reject this pelvis command (%s): 0 < speed <= %.3g m/s\n",
                    aw_reason_name(r), cfg.max_pelvis_speed_m_s);
            return 1;
        }
        ch = LCM_CH_PELVIS_CMD;
        n = armlcm_pelvis_command_t_encode(buf, 0, BUF_MAX, &p);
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
