"""The UniGrasp baseline contact generator (issue 13)."""
