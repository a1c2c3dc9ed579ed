"""The benchmark's peers (diffrax, numbalsoda) are optional: a missing one is skipped with its reason."""

from __future__ import annotations

from dzsym.benchmarks.peers import PEERS, Peer, available


def test_a_peer_whose_package_is_missing_is_skipped_with_the_reason():
    missing = Peer("nowhere", ("numpy", "dzsym_no_such_package"), "a peer that cannot be installed", "blind")
    reason = available(missing)
    assert reason.startswith("dzsym_no_such_package does not import (ModuleNotFoundError")
    assert "\n" not in reason


def test_the_peers_are_listed_once_each_with_how_they_meet_the_switches():
    labels = [peer.label for peer in PEERS]
    assert labels == ["diffrax_tsit5", "numbalsoda_lsoda"] and len(set(labels)) == len(labels)
    assert all(peer.switches and peer.packages for peer in PEERS)
