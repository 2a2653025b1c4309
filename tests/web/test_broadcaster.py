"""The broadcaster: numbered events, replay, bounded queues, slow clients dropped."""

from __future__ import annotations

import time

import pytest

from app.web.broadcaster import Broadcaster

pytestmark = pytest.mark.anyio


async def test_publish_when_clients_connected_then_each_gets_numbered_events() -> None:
    broadcaster = Broadcaster(first_id=1, clients_every=0)
    first, _ = broadcaster.subscribe()
    second, _ = broadcaster.subscribe()
    event = broadcaster.publish("tick", {"tick": 1})
    # first saw its own connection (1), the second's (2), then the tick (3)
    assert [first.queue.get_nowait().id for _ in range(3)] == [1, 2, 3]
    assert [second.queue.get_nowait().id for _ in range(2)] == [2, 3]
    assert (event.id, broadcaster.last_id) == (3, 3)


async def test_subscribe_when_connecting_then_clients_event_with_count() -> None:
    broadcaster = Broadcaster(first_id=1, clients_every=0)
    client, backlog = broadcaster.subscribe()
    event = await client.next_event()
    assert backlog is None
    assert event is not None and (event.name, event.data) == ("clients", {"count": 1})


async def test_backlog_when_id_in_replay_then_events_after_it() -> None:
    broadcaster = Broadcaster(replay=10, first_id=1)
    for tick in range(5):
        broadcaster.publish("tick", {"tick": tick})
    backlog = broadcaster.backlog(2)
    assert backlog is not None and [e.id for e in backlog] == [3, 4, 5]
    assert broadcaster.backlog(5) == []


@pytest.mark.parametrize("last_id", [None, 1, 99, -1])
async def test_backlog_when_id_too_old_or_unknown_then_none(last_id: int | None) -> None:
    broadcaster = Broadcaster(replay=3, first_id=1)
    for tick in range(6):
        broadcaster.publish("tick", {"tick": tick})
    assert broadcaster.backlog(last_id) is None
    assert broadcaster.backlog(3) is not None  # 4, 5 and 6 are still kept


async def test_publish_when_client_queue_full_then_client_dropped_and_count_published() -> None:
    broadcaster = Broadcaster(queue_size=3, first_id=1, clients_every=0)
    slow, _ = broadcaster.subscribe()
    fast, _ = broadcaster.subscribe()

    def drain_fast() -> list[str]:
        return [fast.queue.get_nowait().name for _ in range(fast.queue.qsize())]

    drain_fast()
    broadcaster.publish("tick", {"tick": 1})  # slow now holds clients, clients, tick: full
    drain_fast()
    assert not slow.dropped
    broadcaster.publish("tick", {"tick": 2})
    assert slow.dropped and broadcaster.client_count == 1
    assert broadcaster.dropped_count == 1
    assert await slow.next_event() is None
    assert drain_fast() == ["tick", "clients"]
    assert broadcaster.backlog(0) is not None  # the replay buffer still has everything


async def test_unsubscribe_when_client_leaves_then_count_drops_and_idempotent() -> None:
    broadcaster = Broadcaster(first_id=1, clients_every=0)
    stay, _ = broadcaster.subscribe()
    leave, _ = broadcaster.subscribe()
    broadcaster.unsubscribe(leave)
    broadcaster.unsubscribe(leave)
    counts = [stay.queue.get_nowait().data["count"] for _ in range(stay.queue.qsize())]
    assert counts == [1, 2, 1]


async def test_close_when_clients_waiting_then_their_streams_end() -> None:
    broadcaster = Broadcaster(first_id=1, clients_every=0)
    client, _ = broadcaster.subscribe()
    client.queue.get_nowait()
    broadcaster.close()
    assert await client.next_event() is None
    assert broadcaster.client_count == 0


async def test_ids_when_broadcaster_made_later_then_above_every_earlier_id() -> None:
    earlier = Broadcaster()
    for tick in range(100):
        earlier.publish("tick", {"tick": tick})
    time.sleep(0.001)  # the ids assume fewer than a million events a second
    later = Broadcaster()
    assert later.publish("tick", {"tick": 0}).id > earlier.last_id
    assert later.backlog(earlier.last_id) is None
    assert later.last_id < 2**53  # exact as a JavaScript number
