/*
 * bench_lcm_link - what the control thread pays for LCM: lcm_link_post_status
 * / _joint_state (encode into a ring slot) and lcm_link_rx_pop, plus the
 * receive thread's check + decode of a goal. Offline link (no network), the
 * ring drained by this thread between posts. Writes a flat JSON fragment.
 *
 * usage: bench_lcm_link OUT.json
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "lcm_link.h"

#define N 200000

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double samples[N];

static void stats(const char *name, FILE *out, int *first)
{
    double sum = 0;
    int i;
    for (i = 0; i < N; i++) {
        sum += samples[i];
    }
    qsort(samples, N, sizeof samples[0], cmp);
    fprintf(out, "%s\"lcm_%s_ns_mean\": %.1f, \"lcm_%s_ns_p99\": %.1f, \"lcm_%s_ns_max\": %.1f", *first ? "" : ", ", name,
            sum / N, name, samples[(int)(0.99 * N)], name, samples[N - 1]);
    printf("%-22s mean %8.1f ns  p99 %8.1f ns  max %9.1f ns\n", name, sum / N, samples[(int)(0.99 * N)], samples[N - 1]);
    *first = 0;
}

int main(int argc, char **argv)
{
    lcm_link_config_t c;
    lcm_link_t *L;
    FILE *out;
    int i, first = 1;
    double w[6] = {0.1, 0.2, 0.3, 0.4, 0, 0}, q[7] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7};
    armlcm_controller_status_t st;
    armlcm_joint_state_t js = {.n_joints = 7, .position_rad = q, .velocity_rad_s = q, .torque_nm = q};
    armlcm_cartesian_goal_t g;
    unsigned char goal_buf[512];
    int goal_len;
    lcm_link_stats_buf_t sb;
    lcm_link_rx_msg_t m;

    if (argc != 2) {
        fprintf(stderr, "usage: bench_lcm_link OUT.json\n");
        return 2;
    }
    lcm_link_config_default(&c);
    c.url[0] = '\0';
    c.tx_queue_slots = 1000;
    if (lcm_link_open(&L, &c) != LCM_LINK_OK) {
        return 1;
    }
    memset(&st, 0, sizeof st);
    st.robot = (char *)(uintptr_t)"wam7";
    st.state_reason = (char *)(uintptr_t)"bench";
    st.strategy.n_strategies = 6;
    st.strategy.blend_weight = w;
    memset(&g, 0, sizeof g);
    g.kind = ARMLCM_CARTESIAN_GOAL_T_KIND_POSE;
    g.target.quat_wxyz[0] = 1;
    g.speed_m_s = 0.1;
    g.fixed_joint = -1;
    goal_len = armlcm_cartesian_goal_t_encode(goal_buf, 0, sizeof goal_buf, &g);

    out = fopen(argv[1], "w");
    if (!out) {
        perror(argv[1]);
        return 1;
    }
    fputc('{', out);
    /* the ring is refilled in chunks of c.tx_queue_slots; reopening (outside the timing) empties it */
    for (i = 0; i < N; i++) {
        double t0;
        if (i % c.tx_queue_slots == 0) {
            lcm_link_close(L);
            lcm_link_open(&L, &c);
        }
        lcm_link_fill_stats(L, &st.lcm, &sb);
        t0 = now_ns();
        lcm_link_post_status(L, &st);
        samples[i] = now_ns() - t0;
    }
    stats("post_status", out, &first);
    for (i = 0; i < N; i++) {
        double t0;
        if (i % c.tx_queue_slots == 0) {
            lcm_link_close(L);
            lcm_link_open(&L, &c);
        }
        t0 = now_ns();
        lcm_link_post_joint_state(L, &js);
        samples[i] = now_ns() - t0;
    }
    stats("post_joint_state", out, &first);
    for (i = 0; i < N; i++) {
        double t0 = now_ns();
        lcm_link_inject(L, "ARM_GOAL", goal_buf, goal_len);
        samples[i] = now_ns() - t0;
        (void)lcm_link_rx_pop(L, &m);
    }
    stats("check_decode_goal", out, &first);
    for (i = 0; i < N; i++) {
        double t0;
        lcm_link_inject(L, "ARM_GOAL", goal_buf, goal_len);
        t0 = now_ns();
        (void)lcm_link_rx_pop(L, &m);
        samples[i] = now_ns() - t0;
    }
    stats("rx_pop", out, &first);
    fprintf(out, "}\n");
    fclose(out);
    lcm_link_close(L);
    return 0;
}
