"""`qbo eval`: the evidence.  methods (the registry of what is compared), harness (the
worlds, the supervised run, results.csv and summary.json), workers (the process
pool), stats (success intervals), plots (the pictures)."""
