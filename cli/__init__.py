"""The `ccr-replay` command line (installed as `ccr_replay_cli`): parsing, progress, exit codes."""
