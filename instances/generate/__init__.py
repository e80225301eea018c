"""Instance generators: random farms (generator) and random distance matrices (random_matrix)."""
