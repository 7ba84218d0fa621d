<?xml version="1.0" encoding="UTF-8" ?>
<!-- Tests only: Fast DDS 2.14's intra-process delivery between participants of one process
     (every test has a context of its own) deadlocked twice in a full test run, its
     discovery thread waiting in StatefulWriter::intraprocess_heartbeat (the class of
     eProsima/Fast-DDS#6193). Off, the participants talk over shared memory instead. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <library_settings>
        <intraprocess_delivery>OFF</intraprocess_delivery>
    </library_settings>
</dds>
