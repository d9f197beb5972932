# Every configured motion-capture body, published on each update.
Header header                # frame_id = world frame
pf_tracker/BodyState[] bodies
