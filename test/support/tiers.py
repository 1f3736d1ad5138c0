"""placeholder"""
def mark_fast_tier(items):
    pass
