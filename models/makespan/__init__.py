"""The makespan lower bound: the best proven bound within a deadline (bounds), the column generation over machine
routes (colgen) and its compiled pricing (pricing)."""
