"""CLI commands of the validation workflow (validate, advancements study, report): registered on
phevsim.cli.app. (Filled in by the validation work of issue #5.)"""
