"""`dbn network SCENARIO --format …`: a scenario's network printed without a service."""

from __future__ import annotations

import io
import json

import networkx as nx
import pytest

from app.cli import main


def test_cli_network_when_graphml_then_networkx_reads_the_scenario_network(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["network", "fig-4-8", "--format", "graphml"]) == 0

    graph = nx.read_graphml(io.StringIO(capsys.readouterr().out), force_multigraph=True)
    goals = sorted(n for n, d in graph.nodes(data=True) if d["kind"] == "goal")
    assert goals == ["G1", "G2"]
    behaviours = [n for n, d in graph.nodes(data=True) if d["kind"] == "behaviour"]
    assert len(behaviours) == 8


def test_cli_network_when_grid_ticks_then_same_as_json_default_and_seeded(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["network", "dbn-cake", "--ticks", "150", "--seed", "0"]) == 0
    first = json.loads(capsys.readouterr().out)
    assert main(["network", "dbn-cake", "--ticks", "150", "--seed", "0", "--format", "json"]) == 0
    again = json.loads(capsys.readouterr().out)

    assert first == again
    assert first["multigraph"] is True
    assert len(first["nodes"]) > 2


def test_cli_network_when_ticks_negative_then_error_exit(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["network", "dbn-cake", "--ticks", "-1"]) == 2
    assert "ticks must be at least 0" in capsys.readouterr().err
