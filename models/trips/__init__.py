"""Capacitated trips: the trip covering LP (:mod:`models.trips.bound`) and its q-route pricing
(:mod:`models.trips.pricing`), a lower bound for the distance and fuel objectives."""

from models.trips.bound import TripBound, TripBoundParams, trip_bound

__all__ = ["TripBound", "TripBoundParams", "trip_bound"]
