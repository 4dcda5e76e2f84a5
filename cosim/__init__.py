"""The generic co-simulation engine: systems, scenarios, master algorithms, the compiled
engine, slaves, events, observers, results, SSP and sweeps. It knows no paper study."""
