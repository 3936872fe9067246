#include "ctl_report.h"

#include <stdio.h>
#include <string.h>

#include "bus_config.h"

void ctl_fault_log_add(ctl_fault_log_t *log, const app_ctl_t *a, const app_fault_event_t *fe)
{
    if (log->n >= CTL_FAULT_LOG_MAX) {
        log->dropped++;
        return;
    }
    ctl_fault_entry_t *f = &log->e[log->n++];
    f->t_s = a->t_s;
    f->cycle = a->cycle;
    f->code = fe->code;
    f->severity = fe->severity;
    ctl_escape_text(fe->text, f->text, sizeof f->text);
}

char *ctl_escape_text(const char *in, char *out, size_t len)
{
    if (len == 0) {
        return out;
    }
    size_t o = 0;
    for (; in != NULL && *in; in++) {
        unsigned char c = (unsigned char)*in;
        char esc[5];
        if (c < 0x20 || c >= 0x7F) {
            snprintf(esc, sizeof esc, "\\x%02X", c);
        } else if (c == '\\') {
            snprintf(esc, sizeof esc, "\\\\");
        } else {
            esc[0] = (char)c;
            esc[1] = '\0';
        }
        size_t n = strlen(esc);
        if (o + n >= len) {
            break;
        }
        memcpy(out + o, esc, n);
        o += n;
    }
    out[o] = '\0';
    return out;
}

void ctl_json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\') {
            fputc('\\', f);
            fputc(c, f);
        } else if (c < 0x20 || c == 0x7F) {
            fprintf(f, "\\u%04x", c);
        } else {
            fputc(c, f);
        }
    }
    fputc('"', f);
}

const char *ctl_run_status_name(ctl_run_status_t s)
{
    switch (s) {
    case CTL_RUN_COMPLETED:
        return "completed";
    case CTL_RUN_TIMEOUT:
        return "timeout";
    case CTL_RUN_FAULT:
        return "fault";
    case CTL_RUN_STARTUP_FAILED:
        return "startup_failed";
    case CTL_RUN_INTERRUPTED:
        return "interrupted";
    }
    return "unknown";
}

static void write_timing(FILE *f, const ctl_report_t *r)
{
    rt_summary_t sm = rt_stats_summary(r->rs);
    fprintf(f, "  \"rate_hz\": %.6g,\n", r->app->p.rate_hz);
    fprintf(f, "  \"duration_s\": %.6f,\n", r->app->t_s);
    fprintf(f, "  \"overruns\": %llu,\n", (unsigned long long)sm.overruns);
    fprintf(f, "  \"period_min_us\": %.3f,\n  \"period_mean_us\": %.3f,\n  \"period_max_us\": %.3f,\n", sm.min_us,
            sm.mean_us, sm.max_us);
    fprintf(f, "  \"period_p99_us\": %.3f,\n", sm.p99_us);
    fprintf(f, "  \"jitter_p99_us\": %.3f,\n  \"jitter_max_us\": %.3f,\n  \"compute_max_us\": %.3f,\n",
            sm.jitter_p99_us, sm.jitter_max_us, sm.max_work_us);
    fprintf(f, "  \"missed_releases\": %llu,\n", (unsigned long long)sm.missed_releases);
    fprintf(f, "  \"sched_fifo\": %s,\n  \"mlockall\": %s,\n", r->rts->fifo ? "true" : "false",
            r->rts->memlocked ? "true" : "false");
    fprintf(f, "  \"rt_cpu\": %d,\n  \"plant_cpu\": %d,\n  \"latency_qos\": %s,\n", r->rts->pinned ? r->rts->cpu : -1,
            r->plant_cpu, r->rts->latency_qos ? "true" : "false");
}

static void write_bus(FILE *f, const wam_bus_t *wb, int miss_cycles_fault)
{
    fprintf(f, "  \"can_lost_replies\": %llu,\n  \"can_late_replies\": %llu,\n  \"can_retries\": %llu,\n",
            (unsigned long long)wb->stats.lost_replies, (unsigned long long)wb->stats.late_replies,
            (unsigned long long)wb->stats.retries);
    fprintf(f, "  \"can_resync_markers\": %llu,\n  \"can_unconfirmed_replies\": %llu,\n  \"can_safety_broadcasts\": %llu,\n",
            (unsigned long long)wb->stats.resync_markers, (unsigned long long)wb->stats.unconfirmed_replies,
            (unsigned long long)wb->stats.safety_broadcasts);
    fprintf(f, "  \"can_torque_saturations\": %llu,\n", (unsigned long long)wb->stats.saturated);
    fprintf(f, "  \"can_degraded_cycles\": %llu,\n  \"can_max_consecutive_miss\": %d,\n",
            (unsigned long long)wb->stats.degraded_cycles, wb->stats.max_consecutive_miss);
    fprintf(f, "  \"can_bus_state\": \"%s\",\n", can_state_name(can_get_state(wb->can)));
    fprintf(f, "  \"miss_cycles_fault\": %d,\n", miss_cycles_fault);
}

static void write_lcm(FILE *f, const lcm_link_t *link)
{
    /* the inbound LCM channels: what arrived, what was accepted, what lcm_link rejected */
    static const lcm_link_channel_t in_ch[] = {LCM_CH_GOAL, LCM_CH_OPERATOR_CMD, LCM_CH_SCENE, LCM_CH_PELVIS_CMD};
    static const char *const in_name[] = {"ARM_GOAL", "ARM_OPERATOR_CMD", "ARM_SCENE", "ARM_PELVIS_CMD"};
    fprintf(f, "  \"lcm_inbound\": {");
    for (int c = 0; c < 4; c++) {
        lcm_link_channel_counts_t cc;
        lcm_link_channel_counts(link, in_ch[c], &cc);
        int64_t rej = 0;
        for (int k = 0; k < AW_N_REASONS; k++) {
            rej += cc.rejected[k];
        }
        fprintf(f, "%s\"%s\": {\"received\": %lld, \"accepted\": %lld, \"rejected\": %lld}", c ? ", " : "",
                in_name[c], (long long)cc.received, (long long)cc.accepted, (long long)rej);
    }
    lcm_link_tx_counts_t tc;
    lcm_link_tx_counts(link, &tc);
    fprintf(f, "},\n  \"lcm_rx_dropped_full\": %lld,\n  \"lcm_tx_dropped_full\": %lld,\n",
            (long long)tc.rx_dropped_full, (long long)tc.tx_dropped_full);
}

static void write_faults(FILE *f, const ctl_fault_seen_t *s, const ctl_fault_log_t *log)
{
    fprintf(f,
            "  \"fault_inject_cycle\": %lld,\n  \"first_fault_cycle\": %lld,\n  \"first_fault_state\": \"%s\",\n"
            "  \"link_first_miss_cycle\": %lld,\n  \"safe_cycle\": %lld,\n  \"refused_goal_cycle\": %lld,\n",
            (long long)s->inject_cycle, (long long)s->first_fault_cycle,
            s->first_fault_cycle >= 0 ? supervisor_state_name((sup_state_t)s->first_fault_state) : "",
            (long long)s->link_first_miss_cycle, (long long)s->safe_cycle, (long long)s->refused_goal_cycle);
    fprintf(f, "  \"faults_truncated\": %s,\n  \"faults_dropped\": %llu,\n", log->dropped ? "true" : "false",
            (unsigned long long)log->dropped);
    fprintf(f, "  \"faults\": [");
    for (int k = 0; k < log->n; k++) {
        const ctl_fault_entry_t *e = &log->e[k];
        fprintf(f, "%s{\"t_s\": %.4f, \"cycle\": %u, \"code\": %d, \"name\": \"%s\", \"severity\": %d, \"text\": ",
                k ? ", " : "", e->t_s, (unsigned)e->cycle, (int)e->code, app_fault_name(e->code), e->severity);
        ctl_json_string(f, e->text);
        fprintf(f, "}");
    }
    fprintf(f, "],\n");
}

int ctl_report_write(const char *path, const ctl_report_t *r)
{
    FILE *f = fopen(path, "w");
    if (f == NULL) {
        return -1;
    }
    fprintf(f, "{\n  \"scenario\": ");
    ctl_json_string(f, r->name);
    fprintf(f, ",\n  \"status\": \"%s\",\n", ctl_run_status_name(r->status));
    if (r->status == CTL_RUN_INTERRUPTED) {
        fprintf(f, "  \"interrupted_by\": \"%s\",\n", r->signal == 2 ? "SIGINT" : r->signal == 15 ? "SIGTERM" : "signal");
    }
    fprintf(f, "  \"mode\": \"%s\",\n  \"can_transport_controller\": ", r->mode);
    ctl_json_string(f, r->transport);
    fprintf(f, ",\n");
    write_timing(f, r);
    write_bus(f, r->wb, r->wb->cfg ? r->wb->cfg->miss_cycles_fault : 0);
    if (r->link != NULL) {
        write_lcm(f, r->link);
    }
    write_faults(f, r->seen, r->faults);
    if (r->plant_json != NULL) {
        r->plant_json(f);
        fprintf(f, ",\n");
    }
    if (r->body != NULL) {
        app_body_write_json(r->body, f);
        fprintf(f, ",\n");
    }
    app_metrics_write_json(r->app, f);
    fprintf(f, "}\n");
    return fclose(f);
}
