"""rclpy.service.Service: answers requests on `rq/<name>Request` via `rr/<name>Reply`."""
import time

from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState
from cyclonedds.internal import InvalidSample
from cyclonedds.qos import Policy

from rlp_underlay import dds

# rmw_cyclonedds waits this long for the client's reply reader before replying.
_REPLY_READER_WAIT_S = 0.1


class Service:

    def __init__(self, node, srv_type, srv_name, callback, callback_group, qos_profile):
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        self._node = node
        self.srv_type = srv_type
        self.srv_name = srv_name
        self.callback = callback
        self.callback_group = callback_group
        self.qos_profile = qos_profile
        request_topic, reply_topic = 'rq' + srv_name + 'Request', 'rr' + srv_name + 'Reply'
        csid = node.context._next_csid()
        hash_ = srv_type._TYPE_HASH
        user_data = dds.service_user_data('serviceid', csid, hash_)
        qos = dds.endpoint_qos(qos_profile, user_data)
        reader_qos = dds.endpoint_qos(qos_profile, user_data, reader=True)
        participant = node.context._participant
        self._reader = DataReader(
            participant, node._dds_topic(request_topic, srv_type._dds_request_type), reader_qos)
        self._writer = DataWriter(
            participant, node._dds_topic(reply_topic, srv_type._dds_response_type), qos)
        self._condition = ReadCondition(
            self._reader, SampleState.Any | ViewState.Any | InstanceState.Any)
        self._gids = (dds.guid_bytes(self._reader), dds.guid_bytes(self._writer))

    @property
    def service_name(self):
        return self.srv_name

    @property
    def handle(self):
        return self._reader

    def _take(self):
        while True:
            samples = self._reader.take(N=1)
            if not samples:
                return None
            sample = samples[0]
            if isinstance(sample, InvalidSample):
                continue
            request, guid, seq = self.srv_type._request_from_dds(sample)
            return request, (guid, seq, sample.sample_info.publication_handle)

    def _execute(self, taken):
        request, header = taken
        response = self.callback(request, self.srv_type.Response())
        if response is None:
            self._node.get_logger().warning(
                f"service '{self.srv_name}' callback returned None instead of a response")
            return
        self.send_response(response, header)

    def send_response(self, response, header):
        if not isinstance(response, self.srv_type.Response):
            raise TypeError(f'Expected {self.srv_type.Response.__name__}, got '
                            f'{type(response).__name__}')
        guid, seq, writer_handle = header
        if self._wait_for_reply_reader(writer_handle):
            self._writer.write(self.srv_type._response_to_dds(response, guid, seq))

    def _wait_for_reply_reader(self, request_writer_handle):
        """As rmw_cyclonedds: reply once the client's reply reader has matched (<= 100 ms)."""
        try:
            writer_info = self._reader.get_matched_publication_data(request_writer_handle)
        except Exception:
            writer_info = None
        if writer_info is None:
            return False  # the client is gone
        clientid = dds.parse_user_data(_user_data(writer_info)).get('clientid')
        if clientid is None:
            return True
        deadline = time.monotonic() + _REPLY_READER_WAIT_S
        while True:
            for handle in self._writer.get_matched_subscriptions():
                try:
                    reader_info = self._writer.get_matched_subscription_data(handle)
                except Exception:
                    continue
                if dds.parse_user_data(_user_data(reader_info)).get('clientid') == clientid:
                    return True
            if time.monotonic() > deadline:
                return False
            time.sleep(0.002)

    def destroy(self):
        self._node.destroy_service(self)

    def _destroy(self):
        for gid, is_writer in zip(self._gids, (False, True)):
            self._node._graph_dissociate(gid, is_writer)
        dds.delete_entity(self._condition)
        dds.delete_entity(self._reader)
        dds.delete_entity(self._writer)
        self._reader = self._writer = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.destroy()


def _user_data(endpoint_info):
    try:
        return endpoint_info.qos[Policy.Userdata].data
    except (KeyError, TypeError, AttributeError):
        return b''
