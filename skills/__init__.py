"""Scripted mink IK skills that execute symbolic actions physically (arrives with its own issue).

Skills take typed arguments (node ids, regions), never script text, and return typed results.
"""
