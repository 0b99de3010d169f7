"""Results analysis, torch-free: read committed run directories (`runs`), tables (`table`, `paper_table`),
statistics (`stats`), comparisons of trained networks over episodes (`paired`, `seed_spread`, `power`) and
of architectures over training runs (`claims`, `seed_power`), training costs and curves (`costs`,
`curves`), and the generated blocks of the documents (`refresh`). Each module with a `main` is a command:
`python -m act_iace.analysis.<module> --help`. Rollouts in simulation live in `act_iace.evaluation`."""
