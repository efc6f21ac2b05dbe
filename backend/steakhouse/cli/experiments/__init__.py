"""Sub-commands of `steakhouse experiment`, one module each (see steakhouse.cli.experiment)."""
