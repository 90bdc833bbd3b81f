"""Ground tooling: build, GDS launch, dictionary checks, sequence dry runs, map preparation."""
