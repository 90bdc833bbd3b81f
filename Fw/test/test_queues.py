"""Queues under bursts: FPP `block` suspends the sending thread in virtual time until there is
room (Fw/threads.py), so a queue never holds more than its depth; a sender on no thread
asserts; the receiver's own follow-on messages take the room its handler made; waits that
would deadlock assert; guarded ports exclude a second thread while the first waits inside;
the runtime's `deliver` holds an input OS thread while its callback waits (back-pressure)."""
import threading
import time

import pytest

from Fw.component import BUSY, UNTIL_INPUT, QueueFullAssert
from Fw.packets import build_command
from Fw.runtime import Runtime
from Fw.threads import CannotWait
from Fw.test.kitchen import QueuedRelay, Relay
from Fw.test.test_ticks import Client
from Svc.CmdDispatcher.CmdDispatcher import CmdDispatcher
from Svc.EventManager.EventManager import EventManager


def full_queue():
    """A runtime and a queued receiver of depth 1 holding one message (0): nothing takes it
    out until the test calls `dispatch_one`. Returns (runtime, receiver, its dataIn)."""
    runtime = Runtime()
    receiver = QueuedRelay("receiver", 1)
    receiver.start(runtime)
    entry = receiver.input_entry("dataIn", 0)
    entry(0)
    return runtime, receiver, entry


def test_a_depth_4_queue_never_holds_more_than_4():
    """1,000 messages from one sender into a queue of 4: the sender is held back at every put
    until the receiver's thread has taken one, and nothing is lost or reordered."""
    runtime = Runtime()
    taken = []
    receiver = Relay("receiver", 4, on_data=lambda relay, value: taken.append(value))
    receiver.start(runtime)
    entry = receiver.input_entry("dataIn", 0)
    held = []

    def sender():
        for i in range(1000):
            entry(i)
            held.append(i + 1 - len(taken))   # sent but not yet taken: what the queue holds
    runtime.thread(sender)
    runtime.run_for(1000)
    assert taken == list(range(1000))
    assert max(held) == 4 and receiver.queue.high_water == 4
    assert receiver.queue.blocked_puts >= 996 and receiver.queue.waiting == 0


def test_a_blocked_sender_resumes_in_time_order_and_its_later_outputs_follow_the_put():
    """The receiver takes one message every 100 µs: the sender's fifth put returns at 100 µs,
    right after the first take, and what the sender does after its last put comes after it."""
    runtime = Runtime()
    trace = []
    receiver = QueuedRelay("receiver", 4)
    receiver.set_output("dataOut", 0, lambda value: trace.append((runtime.now_us, "taken", value)))
    receiver.start(runtime)
    runtime.every(100, receiver.dispatch_one)

    def burst(sender, value):
        for i in range(8):
            sender.dataOut_out(0, i)
            trace.append((runtime.now_us, "sent", i))
        sender.dataOut_out(1, 99)
    sender = Relay("sender", on_data=burst)
    sender.set_output("dataOut", 0, receiver.input_entry("dataIn", 0))
    sender.set_output("dataOut", 1, lambda value: trace.append((runtime.now_us, "after", value)))
    sender.start(runtime)
    sender.input_entry("dataIn", 0)(0)
    runtime.run_for(1000)
    assert trace == [(0, "sent", 0), (0, "sent", 1), (0, "sent", 2), (0, "sent", 3),
                     (100, "taken", 0), (100, "sent", 4), (200, "taken", 1), (200, "sent", 5),
                     (300, "taken", 2), (300, "sent", 6), (400, "taken", 3), (400, "sent", 7),
                     (400, "after", 99), (500, "taken", 4), (600, "taken", 5),
                     (700, "taken", 6), (800, "taken", 7)]


def test_a_sender_on_no_thread_gets_the_assertion():
    """A direct call (a test, a tick, start-up) cannot wait: a full `block` queue asserts,
    naming the queue and the port, and the queue keeps its bound."""
    receiver = Relay("receiver", 4)
    receiver.start(Runtime())
    entry = receiver.input_entry("dataIn", 0)
    for i in range(4):
        entry(i)
    with pytest.raises(QueueFullAssert, match=r"receiver: queue full \(depth 4\) at `block` "
                                              r"port dataIn: the caller is on no thread"):
        entry(4)
    assert len(receiver.queue) == 4


def test_a_timer_callback_waits_for_room():
    runtime, receiver, entry = full_queue()
    returned = []
    runtime.after(10, lambda: (entry(5), returned.append(runtime.now_us)))
    runtime.after(100, receiver.dispatch_one)
    runtime.run_for(50)
    assert returned == [] and receiver.queue.waiting == 1
    runtime.run_for(100)
    assert returned == [100] and receiver.taken == [0] and len(receiver.queue) == 1


def test_a_posted_callback_that_waits_holds_back_no_other():
    """Each callback handed over by another OS thread runs as if on a thread of its own."""
    runtime, receiver, entry = full_queue()
    ran = []
    runtime.post(lambda: (entry(1), ran.append("first")))
    runtime.post(lambda: ran.append("second"))
    runtime.enable_external_input()
    runtime.run_for(5_000)
    assert ran == ["second"] and receiver.queue.waiting == 1
    receiver.dispatch_one()
    runtime.run_for(5_000)
    assert ran == ["second", "first"]


def test_a_rate_group_tick_cannot_wait():
    """A tick runs the drivers in one slot of its instant (F Prime's driver runs off a timer):
    it never waits, so a full `block` queue asserts there."""
    runtime, receiver, entry = full_queue()
    client = Client(runtime)
    client.on_tick = lambda: entry(1)
    runtime.ticker.add(client, 100, skip=False)
    with pytest.raises(QueueFullAssert, match="receiver: queue full .* cannot wait"):
        runtime.run_for(150)


def test_the_receivers_own_follow_on_message_takes_the_room_its_handler_made():
    """Its thread could never wait for itself: its message goes in ahead of a waiting sender."""
    runtime = Runtime()
    order = []

    def handle(relay, value):
        order.append(value)
        if value == 0:
            relay.dataOut_out(0, 100)
    receiver = Relay("receiver", 2, on_data=handle)
    receiver.set_output("dataOut", 0, receiver.input_entry("dataIn", 0))
    receiver.start(runtime)
    entry = receiver.input_entry("dataIn", 0)
    runtime.thread(lambda: [entry(i) for i in range(4)])
    runtime.run_for(100)
    assert order == [0, 1, 100, 2, 3]


def test_a_thread_that_would_wait_for_itself_asserts():
    runtime = Runtime()

    def handle(relay, value):
        if value == 0:
            relay.dataOut_out(0, 100)     # takes the room it just made
            relay.dataOut_out(0, 101)     # full, and only this thread empties it
    receiver = Relay("receiver", 1, on_data=handle)
    receiver.set_output("dataOut", 0, receiver.input_entry("dataIn", 0))
    receiver.start(runtime)
    receiver.input_entry("dataIn", 0)(0)
    with pytest.raises(QueueFullAssert, match="receiver thread waiting here would deadlock"):
        runtime.run_for(10)


def test_two_threads_waiting_for_each_other_assert_instead_of_hanging():
    runtime = Runtime()

    def twice(relay, value):
        relay.dataOut_out(0, value)
        relay.dataOut_out(0, value)
    a, b = Relay("a", 1, on_data=twice), Relay("b", 1, on_data=twice)
    a.set_output("dataOut", 0, b.input_entry("dataIn", 0))
    b.set_output("dataOut", 0, a.input_entry("dataIn", 0))
    for relay in (a, b):
        relay.start(runtime)
    a.input_entry("dataIn", 0)(1)
    b.input_entry("dataIn", 0)(2)
    with pytest.raises(QueueFullAssert, match="would deadlock"):
        runtime.run_for(10)


def test_a_receiver_powered_off_releases_its_waiting_senders():
    runtime, receiver, entry = full_queue()
    done = []
    runtime.thread(lambda: (entry(1), done.append(runtime.now_us)))
    runtime.run_for(10)
    assert done == [] and receiver.queue.waiting == 1
    receiver.halt()
    runtime.run_for(10)
    assert done == [10] and len(receiver.queue) == 1 and receiver.queue.waiting == 0


def test_a_sender_powered_off_while_waiting_never_goes_on():
    runtime, receiver, entry = full_queue()
    after = []

    def burst(sender, value):
        sender.dataOut_out(0, 1)          # waits
        after.append(value)
    sender = Relay("sender", on_data=burst)
    sender.set_output("dataOut", 0, entry)
    sender.start(runtime)
    sender.input_entry("dataIn", 0)(7)
    runtime.run_for(10)
    assert receiver.queue.waiting == 1
    sender.halt()
    runtime.run_for(10)
    receiver.dispatch_all()
    runtime.run_for(10)
    assert after == [] and receiver.taken == [0] and sender._blocked_in is None
    assert receiver.queue.waiting == 0


def test_a_guarded_port_excludes_a_second_thread_while_the_first_waits_inside():
    runtime, receiver, entry = full_queue()
    trace = []

    def inside(relay, value):
        trace.append(("in", value))
        relay.dataOut_out(1, value)               # waits for room, holding the mutex
        trace.append(("out", value))
    guard = Relay("guard", on_guarded=inside)
    guard.set_output("dataOut", 1, entry)
    guard.start(runtime)
    port = guard.input_entry("guardedIn", 0)
    runtime.thread(port, 1)
    runtime.thread(port, 2)
    runtime.run_for(10)
    assert trace == [("in", 1)]
    with pytest.raises(CannotWait, match="guard: a guarded port is held by"):
        port(3)                                    # a caller on no thread cannot wait for it
    receiver.dispatch_one()
    runtime.run_for(10)
    assert trace == [("in", 1), ("out", 1), ("in", 2)]
    receiver.dispatch_one()
    runtime.run_for(10)
    assert trace == [("in", 1), ("out", 1), ("in", 2), ("out", 2)]


def test_a_thread_waiting_inside_a_call_is_busy_and_wakes_the_rate_groups_when_it_goes_on():
    """Skipping idle cycles stays exact: a component whose thread waits is BUSY to its rate
    group, and a thread that goes on (changing whatever it is in the middle of) makes every
    skipping clock look again at its next tick."""
    runtime, receiver, entry = full_queue()
    client = Client(runtime)
    client.idle_until = float("inf")          # idle until an input
    asked = []
    horizon = client.clock_horizon
    client.clock_horizon = lambda tick_us, period_us: (asked.append(tick_us),
                                                       horizon(tick_us, period_us))[1]
    runtime.ticker.add(client, 100_000, skip=True)
    sender = Relay("sender")
    sender.idle_until = lambda port: UNTIL_INPUT
    sender.set_output("dataOut", 0, entry)
    sender.start(runtime)
    sender.input_entry("dataIn", 0)(1)
    runtime.after(250_000, receiver.dispatch_one)
    runtime.run_for(150_000)
    assert sender.sched_idle_until("dataIn") == BUSY      # waiting inside its handler
    assert asked == [100_000]
    runtime.run_for(300_000)
    assert asked == [100_000, 300_000]                      # woken when the sender went on
    assert sender.sched_idle_until("dataIn") == UNTIL_INPUT


def test_a_burst_into_the_dispatcher_is_not_lost_and_events_keep_up():
    """200 commands from one sender into a queue of 64: all complete, the queue never holds
    more than 64, and the event manager's queue (depth 256, which drops when full) never
    overflows: the threads interleave."""
    runtime = Runtime()
    dispatcher = CmdDispatcher("cmdDisp", 0x100, 64)
    events = EventManager("eventManager", 0x200, 256)
    answered = []
    dispatcher.set_output("compCmdSend", 0, dispatcher.input_entry("CmdDisp", 0))
    dispatcher.set_output("seqCmdStatus", 0, lambda op, context, response:
                          answered.append((context, response)))
    dispatcher.set_output("CmdStatus", 0, dispatcher.input_entry("compCmdStat", 0))
    dispatcher.set_output("Log", 0, events.input_entry("LogRecv", 0))
    events.set_output("PktSend", 0, lambda data, context: None)
    for component in (dispatcher, events):
        component.start(runtime)
    for opcode in dispatcher.registeredOpcodes():
        dispatcher.compCmdReg_handler(0, opcode)
    no_op = build_command(dispatcher.opcode("CMD_NO_OP"), b"")
    send = dispatcher.input_entry("seqCmdBuff", 0)
    runtime.thread(lambda: [send(no_op, context) for context in range(200)])
    runtime.run_for(1000)
    assert answered == [(c, "OK") for c in range(200)]
    assert events.events_dropped == 0 and dispatcher.queue.high_water <= 64
    assert dispatcher.queue.blocked_puts > 0 and dispatcher.queue.waiting == 0


def test_deliver_holds_the_calling_thread_while_its_callback_waits_for_room():
    runtime, receiver, entry = full_queue()
    ran, returned = threading.Event(), threading.Event()
    thread = threading.Thread(target=lambda: (runtime.deliver(lambda: (entry(1), ran.set())),
                                              returned.set()))
    thread.start()
    for _ in range(500):                    # until the thread has handed its call over
        if runtime._posted:
            break
        time.sleep(0.01)
    runtime.enable_external_input()
    runtime.run_for(10_000)
    assert receiver.queue.waiting == 1      # the delivery runs, and waits for room inside...
    assert not ran.is_set() and not returned.is_set()   # ...with its OS thread held
    receiver.dispatch_one()
    runtime.run_for(10_000)
    thread.join(5)
    assert ran.is_set() and returned.is_set() and receiver.taken == [0]


def test_deliver_gives_up_when_told_to_stop():
    runtime = Runtime()
    stop = threading.Event()
    stop.set()
    assert runtime.deliver(lambda: None, stop=stop) is False
