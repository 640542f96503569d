"""Fault scenarios of the lab: ``sensor_faults`` (offline, injected sensor faults)
and ``crash_time`` (the real nodes as processes: crashes, restarts, lab time jumping back or
stalling, signals to the campaign). Each returns what happened, for tests and the fault
report."""
