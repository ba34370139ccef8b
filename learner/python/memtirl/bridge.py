"""seals/imitation bridge"""
