"""Capacitated trips: the trip covering LP (:mod:`models.trips.bound`) and its q-route pricing
(:mod:`models.trips.pricing`), a lower bound for the distance and fuel objectives."""

from models.trips.bound import TripBound, TripBoundParams, TripBranch, trip_bound, trip_branch_and_bound

__all__ = ["TripBound", "TripBoundParams", "TripBranch", "trip_bound", "trip_branch_and_bound"]
