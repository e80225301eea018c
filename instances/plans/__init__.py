"""Plans and parts of plans: constructive plans (construct), optimal entrances of a line order (segments), the
split of a giant tour (split), and re-planning mid-operation (residual)."""
