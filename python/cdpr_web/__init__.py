"""The attendant's web page of the printer, ROS-free: what the page says (plain words, progress,
powder, health, stops, top view), who may act (users, sessions, CSRF, login rate limit), the
record of the actions, and the aiohttp server. The ROS node (tools/attendant_web) only feeds
it the topics and calls the services."""
