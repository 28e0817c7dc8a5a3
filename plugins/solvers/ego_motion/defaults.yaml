# solver/ego_motion — no options.
{}
