"""Replays: each agent's rollout under each condition, recorded in a versioned JSON format,
rendered (frames, GIF, MP4, storyboard, HTML player) and exported.

Second stage of the pipeline: policies x conditions -> replays -> the study server.
"""
