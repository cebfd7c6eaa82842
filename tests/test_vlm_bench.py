"""``bench vlm`` against the loopback fault server, ``bench reading``'s targets, the tables' backend columns."""

import io

import pytest

from reasonnav.vlm.bench import READING_TARGETS, FaultServer, bench_backend, check_targets, vlm_main


def test_fault_server_run_every_call_resolved_tokens_match():
    with FaultServer(fault_rate=0.3, seed=2, stall_s=0.5) as srv:
        res = bench_backend(srv.url, calls=80, timeout=0.25, backoff=0.0, out=io.StringIO())
        assert sum(srv.faults.values()) > 10  # faults were really injected
        assert (res["tokens_in"], res["tokens_out"]) == (srv.tokens_in, srv.tokens_out)
    assert res["crash"] == 0 and res["hang"] == 0
    assert res["ok"] + res["failed"] + res["refused"] == res["calls"] == 80
    assert res["retries"] > 0 and res["reasks"] > 0


def test_bench_vlm_cli_checks_targets(capsys):
    assert vlm_main(["--fault-server", "0.3", "--calls", "40", "--timeout", "0.25", "--strict"]) == 0
    out = capsys.readouterr().out
    assert "tokens equal to the server's own count" in out and "BELOW TARGET" not in out
    assert "choose_landmark" in out and "p95 ms" in out
    with pytest.raises(SystemExit) as info:
        vlm_main([])
    assert info.value.code == 2


def test_bench_vlm_against_a_refusing_server_stops_at_the_first_call(capsys):
    with FaultServer(always=401) as srv:
        assert vlm_main(["--base-url", srv.url, "--calls", "50"]) == 0
        assert srv.requests == 1
    assert "1 refused" in capsys.readouterr().out


def test_figures_below_target_are_printed_as_such():
    out = io.StringIO()
    res = {"label_acc_2m_30deg": 0.99, "label_acc_3m": 0.985, "sign_row_acc_1.2_2m": 0.90,
           "decision_grid_median_ms": 25.0}
    below = check_targets(res, READING_TARGETS, out)
    text = out.getvalue()
    assert below == ["sign rows 1.2-2.0 m, 0-45 deg", "decision median, path distances (what episodes use)"]
    assert text.count("BELOW TARGET") == 2 and "99.0% (target >= 98%) OK" in text
    assert "25.00 (target <= 20) BELOW TARGET" in text


def test_tables_carry_backend_columns_and_flag_fallbacks():
    from reasonnav.evaluation import MAIN_COLUMNS, EpisodeRecord, fallback_section, markdown_table, summarise

    def rec(task, fallbacks, cost):
        return EpisodeRecord(suite="s", task=task, ablation="full", backend="openai", success=True, duration=100.0,
                             distance=20.0, shortest=15.0, decisions=10, vlm_calls=20, tokens=1500, cost=cost,
                             failure_reason="", causes=[], wall_time=50.0, latency_model="measured", log_path="x",
                             tokens_in=1400, tokens_out=100, retries=2, reasks=1, fallbacks=fallbacks,
                             decision_sources={"vlm": 10 - fallbacks, "fallback:closest": fallbacks} if fallbacks
                             else {"vlm": 10})

    rows = summarise([rec("a", 0, 0.01), rec("b", 3, None)])
    row = rows[0]
    assert (row["tokens_in"], row["tokens_out"], row["retries"], row["reasks"]) == (2800, 200, 4, 2)
    assert row["fallbacks"] == 3 and row["fallback_episodes"] == 1 and row["cost_usd"] == "unknown"
    table = markdown_table(rows, MAIN_COLUMNS)
    assert "| Fallbacks |" in table and "3 in 1 of 2 episodes (!)" in table and "unknown" in table
    section = fallback_section([rec("a", 0, 0.0), rec("b", 3, 0.0)])
    assert "full/b: 3 fallback(s)" in section and "full/a" not in section
    assert summarise([rec("a", 0, 0.01)])[0]["fallbacks_text"] == "0"
