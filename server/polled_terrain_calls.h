// TerrainService's and TerrainAdmin's calls on our own polled completion queues: a Follow stream
// is a PolledFollowCall driving its FollowCall, a unary call a PolledUnaryCall, an admin call a
// PolledAdminCall; each answers as the callback API's reactors do (the same FollowCall, the same
// TerrainServiceImpl::AnswerUnary and AdminServiceImpl::Answer*).
#pragma once

#include "admin_service.h"
#include "call_pollers.h"
#include "terrain_service.h"

namespace terrain::server {

// Moves every method of `service` and `admin` onto `pollers`' queues (before the server is
// built); both outlive the pollers.
void ServeOnPollers(CallPollers& pollers, TerrainServiceImpl& service, AdminServiceImpl& admin);

}  // namespace terrain::server
