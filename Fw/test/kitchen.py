"""The FwTest.Kitchen component, built from a model of the Fw pack plus Fw/test/TestComponents.fpp."""
from pathlib import Path

from Fw.component import CMD_OK, component_base
from Fw.model import PROJECT_ROOT, analyze

MODEL_FILES = sorted((PROJECT_ROOT / "Fw" / "Fpp").glob("*.fpp")) + \
    [Path(__file__).with_name("TestComponents.fpp")]
MODEL = analyze(MODEL_FILES)

KitchenBase = component_base("FwTest.Kitchen", MODEL)


class Kitchen(KitchenBase):
    def __init__(self, name="kitchen", base_id=0x1000, queue_depth=4):
        super().__init__(name, base_id, queue_depth)
        self.calls = []
        self.overflows = []
        self.updated = []

    def syncIn_handler(self, portNum, value):
        self.calls.append(("sync", value))
        self.pingOut_out(portNum, value + 1)

    def guardedIn_handler(self, portNum, value):
        self.calls.append(("guarded", value))

    def asyncIn_handler(self, portNum, value):
        self.calls.append(("async", value))

    def hookIn_handler(self, portNum, value):
        self.calls.append(("hook", value))

    def hookIn_overflowHook(self, portNum, value):
        self.overflows.append(value)

    def HOOKED_cmdHandler(self, opCode, cmdSeq, n):
        self.cmdResponse_out(opCode, cmdSeq, CMD_OK)

    def HOOKED_cmdOverflowHook(self, opCode, cmdSeq):
        self.overflows.append(("cmd", opCode, cmdSeq))
        self.cmdResponse_out(opCode, cmdSeq, "BUSY")

    def spill_internalInterfaceHandler(self, value):
        self.calls.append(("spill", value))

    def spill_overflowHook(self, value):
        self.overflows.append(("spill", value))

    def lowIn_handler(self, portNum, value):
        self.calls.append(("low", value))

    def work_internalInterfaceHandler(self, value):
        self.calls.append(("internal", value))

    def SET_POSE_cmdHandler(self, opCode, cmdSeq, pose, name):
        self.log_ACTIVITY_HI_PoseSet(pose, name)
        self.tlmWrite_PoseTlm(pose)
        self.cmdResponse_out(opCode, cmdSeq, CMD_OK)

    def TYPES_cmdHandler(self, opCode, cmdSeq, *values):
        self.calls.append(("types", values))
        self.cmdResponse_out(opCode, cmdSeq, CMD_OK)

    def GUARDED_cmdHandler(self, opCode, cmdSeq):
        self.cmdResponse_out(opCode, cmdSeq, "EXECUTION_ERROR")

    def parameterUpdated(self, id):
        self.updated.append(id)


RelayBase = component_base("FwTest.Relay", MODEL)
QueuedRelayBase = component_base("FwTest.QueuedRelay", MODEL)


class Relay(RelayBase):
    """Calls `on_data(self, value)` / `on_guarded(self, value)` (the test's behaviour) for
    each value taken from `dataIn` / arriving at `guardedIn`; by default passes it on."""

    def __init__(self, name="relay", queue_depth=4, on_data=None, on_guarded=None):
        super().__init__(name, 0, queue_depth)
        self.on_data = on_data or (lambda relay, value: relay.dataOut_out(0, value))
        self.on_guarded = on_guarded or (lambda relay, value: relay.dataOut_out(1, value))

    def dataIn_handler(self, portNum, value):
        self.on_data(self, value)

    def guardedIn_handler(self, portNum, value):
        self.on_guarded(self, value)


class QueuedRelay(QueuedRelayBase):
    def __init__(self, name="queued", queue_depth=4):
        super().__init__(name, 0, queue_depth)
        self.taken = []

    def dataIn_handler(self, portNum, value):
        self.taken.append(value)
        if self.isConnected_dataOut_OutputPort(0):
            self.dataOut_out(0, value)
