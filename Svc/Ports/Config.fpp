@ Number of command ports of the command dispatcher
constant CmdDispatcherComponentCommandPorts = 30

@ Number of sequence (command source) ports of the command dispatcher
constant CmdDispatcherSequencePorts = 5

@ Number of output ports of an active rate group
constant ActiveRateGroupOutputPorts = 10

@ Number of rate groups a rate group driver drives
constant RateGroupDriverRateGroupPorts = 3
